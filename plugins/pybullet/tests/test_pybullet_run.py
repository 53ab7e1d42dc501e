"""A whole run of the bench workcell with the pybullet robot in place of the kinematic one."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import jsonschema
import pytest

from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.testing import BENCH_WORKCELL
from reachflow.workcell import load_workcell
from reachflow.workcell.errors import WorkcellInvalid

KINEMATIC_LINE = "robot: {type: kinematic, speed: 1.0}"
PYBULLET_LINE = "robot: {type: pybullet, speed: 1.0}"


def run_bench(folder: Path, robot_line: str) -> list[dict]:
    assert KINEMATIC_LINE in BENCH_WORKCELL
    folder.mkdir()
    path = folder / "bench.yaml"
    path.write_text(BENCH_WORKCELL.replace(KINEMATIC_LINE, robot_line))
    host = load_host()
    log = folder / "events.jsonl"
    Run(load_workcell(path, host), host, RunOptions(event_logs=[log])).execute()
    return [json.loads(line) for line in log.read_text().splitlines()]


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[dict], list[dict]]:
    folder = tmp_path_factory.mktemp("runs")
    return run_bench(folder / "pybullet", PYBULLET_LINE), run_bench(folder / "kin", KINEMATIC_LINE)


def test_the_bench_run_completes_and_its_events_validate(runs: tuple[list, list]) -> None:
    events, _ = runs
    schema = json.loads(
        resources.files("reachflow").joinpath("schemas/events.schema.json").read_text()
    )
    validator = jsonschema.Draft202012Validator(schema)
    for event in events:
        validator.validate(event)
    assert events[-1]["type"] == "summary" and events[-1]["ended_by"] == "data ended"
    states = {e["state"] for e in events if e["type"] == "robot"}
    assert {"moving", "idle"} <= states
    assert events[-1]["stops"] >= 1  # the dispatcher paused the pybullet robot at least once
    assert "paused" in states or "stopping" in states
    # The simulator measures proximity, so the summary says so even at zero: this run has
    # no hand body in the scene, so nothing was ever near the arm.
    assert events[-1]["contacts"] == 0 and events[-1]["min_distance_m"] is None


def test_it_moves_exactly_like_the_kinematic_robot(runs: tuple[list, list]) -> None:
    # Same planner, same clock: PyBullet only mirrors the joints, so the run is the same.
    pybullet_events, kinematic_events = runs
    robot = [e for e in pybullet_events if e["type"] == "robot"]
    assert robot == [e for e in kinematic_events if e["type"] == "robot"]
    assert len(robot) > 10


def test_the_workcell_validates_the_pybullet_options(tmp_path: Path) -> None:
    path = tmp_path / "bench.yaml"
    path.write_text(BENCH_WORKCELL.replace(KINEMATIC_LINE, "robot: {type: pybullet, gui: 3}"))
    with pytest.raises(WorkcellInvalid, match=r"bench\.yaml:9:\d+: robot\.gui: .*true or false"):
        load_workcell(path, load_host())
