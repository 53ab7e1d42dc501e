"""``--set KEY=VALUE`` and ``--fresh``: reproducible variations of one workcell file."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_cli import reachflow

from reachflow.host import load_host
from reachflow.testing import write_bench_workcell
from reachflow.workcell import check_workcell
from reachflow.workcell.overrides import OverrideError, parse_override


@pytest.fixture
def bench(tmp_path: Path) -> Path:
    return write_bench_workcell(tmp_path)


def test_a_bad_value_is_reported_at_its_set_argument_not_at_a_line(bench: Path) -> None:
    done = reachflow("validate", str(bench), "--set", "sensor.seed=abc")
    assert done.returncode == 2
    line = done.stderr.strip()
    assert line.startswith("--set sensor.seed=abc: sensor.seed: 'abc' is a string; expected an")
    assert str(bench) not in line
    assert "Traceback" not in done.stderr


def test_an_override_changes_what_the_run_does(bench: Path) -> None:
    host = load_host()
    plain = check_workcell(bench, host).workcell
    changed = check_workcell(
        bench, host, [parse_override("robot.speed=0.5"), parse_override("sensor.seed=4")]
    ).workcell
    assert plain is not None and changed is not None
    assert plain.robot.options == {"speed": 1.0}
    assert changed.robot.options == {"speed": 0.5}
    assert changed.sensor.options["seed"] == 4
    assert bench.read_text() == write_bench_workcell(bench.parent, name="x.yaml").read_text()


def test_a_missing_key_is_added_and_checked_like_the_file(bench: Path) -> None:
    done = reachflow("validate", str(bench), "--set", "tracking.ttl_s=-1",
                     "--set", "prediction.method=thesis")
    assert done.returncode == 2
    assert done.stderr.strip().startswith("--set tracking.ttl_s=-1: tracking.ttl_s: -1 is too")
    ok = reachflow("validate", str(bench), "--set", "prediction.method=thesis")
    assert ok.returncode == 0, ok.stderr


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("sensor.seed", "expected KEY=VALUE"),
        ("=3", "expected KEY=VALUE"),
        ("a..b=1", "empty part"),
        ("[0]=1", "starts with a name"),
        ("a=[1, 2", "not YAML"),
    ],
)
def test_a_malformed_set_argument_says_what_is_wrong(text: str, message: str) -> None:
    with pytest.raises(OverrideError, match=message):
        parse_override(text)


def test_list_items_are_addressed_by_index_and_values_are_yaml() -> None:
    override = parse_override("outputs[1].path=out/run.jsonl")
    assert override.path == ("outputs", 1, "path")
    assert parse_override("a.b=0.5").value == 0.5
    assert parse_override("a=[1, 2]").value == [1, 2]
    assert parse_override("a=").value is None
    assert parse_override("a=2024-05-01").value == "2024-05-01"  # as in the file's loader


def test_an_index_past_the_end_is_a_located_error(bench: Path) -> None:
    done = reachflow("validate", str(bench), "--set", "outputs[0].path=x.jsonl")
    assert done.returncode == 2
    assert done.stderr.startswith("--set outputs[0].path=x.jsonl: outputs[0].path:")


def test_a_malformed_set_on_the_command_line_exits_2_without_a_traceback(bench: Path) -> None:
    done = reachflow("run", str(bench), "--set", "nonsense")
    assert done.returncode == 2
    assert "expected KEY=VALUE" in done.stderr and "Traceback" not in done.stderr


def test_fresh_neither_reads_nor_writes_the_library_file(bench: Path) -> None:
    library = bench.parent / "motions.npz"
    library.write_bytes(b"not a library at all")  # a plain run would refuse this file
    plain = reachflow("run", str(bench), "--json")
    assert plain.returncode == 1 and "motions.npz" in plain.stderr
    fresh = reachflow("run", str(bench), "--json", "--fresh")
    assert fresh.returncode == 0, fresh.stderr
    assert json.loads(fresh.stdout)["learnt"] > 0  # it learnt from nothing
    assert library.read_bytes() == b"not a library at all"
    library.unlink()
    again = reachflow("run", str(bench), "--json", "--fresh")
    assert again.returncode == 0
    assert not library.exists()
    assert json.loads(again.stdout)["reaches"] == json.loads(fresh.stdout)["reaches"]


def test_guard_distance_on_a_robot_it_cannot_measure_exits_2_before_opening(bench: Path) -> None:
    done = reachflow("run", str(bench), "--guard", "distance")
    assert done.returncode == 2
    assert done.stderr.strip() == (
        "reachflow: error: --guard distance: the distance guard needs the arm's geometry "
        "(RobotGeometry), which robot type kinematic does not provide; use a robot that "
        "does (pybullet, ur-rtde)"
    )
    both = reachflow("run", str(bench), "--guard", "distance", "--no-predict")
    assert both.returncode == 2 and "drop --no-predict" in both.stderr
