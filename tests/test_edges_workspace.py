"""Hostile positions (1e30 m and beyond) end in a completed run, not a crash in the fit."""

from __future__ import annotations

import json
from pathlib import Path

from reachflow.cli import main
from reachflow.testing import BENCH_SENSOR, write_bench_workcell
from reachflow.workspace import plausible


def _session(tmp_path: Path) -> Path:
    bench = write_bench_workcell(tmp_path)
    csv = tmp_path / "session.csv"
    assert main(["simulate", str(bench), "--out", str(csv), "--reaches", "14"]) == 0
    return csv


def test_plausible_is_a_box_of_finite_coordinates():
    assert plausible((4.9, -4.9, 0.0), 5.0)
    assert not plausible((5.1, 0.0, 0.0), 5.0)
    assert not plausible((0.0, float("nan"), 0.0), 5.0)
    assert not plausible((0.0, 0.0, float("inf")), 5.0)


def test_a_run_of_huge_positions_is_gated_as_lost_with_one_warning(tmp_path, capsys):
    csv = _session(tmp_path)
    lines = csv.read_text().splitlines()
    # Rows 200-400 (a few reaches' worth) become absurd, of growing size.
    for i in range(200, 400):
        t = lines[i].split(",")[0]
        lines[i] = f"{t},1e{30 + i % 270},{-1e300},2e30"
    csv.write_text("\n".join(lines) + "\n")
    bench = write_bench_workcell(
        tmp_path, sensor=f"sensor: {{type: replay, positions: {csv.name}}}"
    )
    log = tmp_path / "run.jsonl"
    capsys.readouterr()
    assert main(["run", str(bench), "--json", "--events", str(log)]) == 0
    out, err = capsys.readouterr()
    summary = json.loads(out)
    assert "this is a bug" not in err
    warnings = [e for e in map(json.loads, log.read_text().splitlines()) if e["type"] == "warning"]
    assert len(warnings) == 1 and "tracking.workspace_m" in warnings[0]["message"]
    assert summary["lost_samples"] >= 200
    assert summary["ended_by"] == "data ended"


def test_the_box_is_a_workcell_option(tmp_path, capsys):
    bench = write_bench_workcell(tmp_path)
    text = bench.read_text().replace(BENCH_SENSOR, BENCH_SENSOR + "\ntracking: {workspace_m: 0.5}")
    bench.write_text(text)
    log = tmp_path / "run.jsonl"
    assert main(["run", str(bench), "--json", "--events", str(log)]) == 0
    summary = json.loads(capsys.readouterr().out)
    # Every area is farther than 0.5 m along some axis from the origin: the hand is gated.
    assert summary["reaches"] == 0 and summary["lost_samples"] == summary["samples"]
