"""A positions replay through ``reachflow run``: the DESIGN.md contract end to end.

`reachflow run` exits 0 when the file ends; events carry the file's time; a broken
file stops the run before it starts, with one located line and no traceback.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from reachflow.cli import main

REPO = Path(__file__).resolve().parents[3]
EVENTS_SCHEMA = REPO / "schemas" / "events.schema.json"

WORKCELL = """\
reachflow: 1
name: replay-bench
sensor: {type: replay, positions: data/session.csv}
areas:
  N:  {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  QC: {center: [0.70, -0.35, 0.80], radius: 0.08, height: 0.10}
prediction: {learn: frozen}   # the replay is under test, not learning (which takes seconds)
"""

N, QC = (0.30, 0.00, 0.80), (0.70, -0.35, 0.80)


def reach_rows(t0: float, reaches: int, rate_hz: float = 30.0) -> list[str]:
    """Dwell 0.5 s, move 1 s in a straight line, alternate N -> QC -> N ...; 3 lost samples
    in the middle of every move."""
    rows, t, here, there = [], t0, N, QC
    step = 1.0 / rate_hz
    for _ in range(reaches):
        for _ in range(int(0.5 * rate_hz)):
            rows.append(f"{t:.4f},{here[0]},{here[1]},{here[2]}")
            t += step
        moves = int(1.0 * rate_hz)
        for i in range(1, moves + 1):
            if moves // 2 <= i < moves // 2 + 3:
                rows.append(f"{t:.4f},,,")
            else:
                s = i / moves
                p = [a + s * (b - a) for a, b in zip(here, there, strict=True)]
                rows.append(f"{t:.4f},{p[0]:.4f},{p[1]:.4f},{p[2]:.4f}")
            t += step
        here, there = there, here
    for _ in range(int(0.5 * rate_hz)):
        rows.append(f"{t:.4f},{here[0]},{here[1]},{here[2]}")
        t += step
    return rows


def make_cell(folder: Path, rows: list[str]) -> Path:
    (folder / "data").mkdir(parents=True, exist_ok=True)
    (folder / "data" / "session.csv").write_text("t,x,y,z\n" + "\n".join(rows) + "\n")
    (folder / "cell.yaml").write_text(WORKCELL)
    return folder / "cell.yaml"


def test_replay_runs_to_the_end_of_the_file_on_its_own_time(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    cell = make_cell(tmp_path / "cell", reach_rows(t0=100.0, reaches=4))
    monkeypatch.chdir(tmp_path)  # relative paths must resolve against the workcell, not here
    events_path = tmp_path / "events.jsonl"
    status = main(["run", str(cell), "--events", str(events_path)])
    assert status == 0, capsys.readouterr().err
    events = [json.loads(line) for line in events_path.read_text().splitlines()]

    validator = jsonschema.Draft202012Validator(json.loads(EVENTS_SCHEMA.read_text()))
    for event in events:
        assert validator.is_valid(event), event
    assert events[-1]["type"] == "summary"
    # The file starts at t=100 s and lasts 4 x 1.5 s + 0.5 s: every event is on file time.
    assert all(100.0 <= e["t"] <= 106.6 for e in events)
    # Four reaches N -> QC -> N -> QC -> N: the hand enters an area five times.
    entered = [e["area"] for e in events if e["type"] == "area" and e["area"] is not None]
    assert entered == ["N", "QC", "N", "QC", "N"]


def test_a_broken_line_stops_the_run_before_it_starts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = reach_rows(t0=0.0, reaches=4)
    rows[150] = rows[150].replace(",", ";", 1)  # line 152: one column
    cell = make_cell(tmp_path, rows)
    events_path = tmp_path / "events.jsonl"
    status = main(["run", str(cell), "--events", str(events_path)])
    err = capsys.readouterr().err
    assert status == 1
    assert "Traceback" not in err
    assert "data/session.csv:152: 3 columns; expected 4" in err
    assert len(err.strip().splitlines()) == 1
    assert not events_path.exists()  # nothing ran, so no log was written
