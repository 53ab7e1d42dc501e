"""The walkthrough of docs/plugins.md: its example distribution, installed and run.

``tests/data/plugins/reachflow-walkthrough/`` is installed the way
tests/test_third_party_plugin.py installs its plugins (the same helper) and driven
through the real ``reachflow`` command: ``plugins --json``, ``validate`` of the
workcells beside it, and ``run`` of the sensor, robot and output with the built-in
``cycle`` task, and of the simulated operator with the ``pybullet`` robot and the
``quality-control`` task. A few contracts are checked in-process as well (the robot's,
the closed-loop source's). The docs section shows every file of the distribution
verbatim, and a test here keeps the two equal.
"""

from __future__ import annotations

import csv
import itertools
import json
import re
import shutil
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
import yaml
from test_third_party_plugin import DATA, install_like_pip, reachflow_cli

from reachflow.api import ComponentContext, RobotScene, RobotStatus, TaskView
from reachflow.clock import SimulatedClock
from reachflow.host import load_host
from reachflow.services import ServiceDirectory
from reachflow.workcell import load_workcell

DIST = DATA / "reachflow-walkthrough"
GUIDE = Path(__file__).resolve().parents[1] / "docs" / "plugins.md"
SECTION = "## Walkthrough: one plugin of each kind"
NEXT_SECTION = "## When a plugin fails to load"



@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    site = tmp_path_factory.mktemp("site-packages")
    install_like_pip(DIST, site)
    return site


@pytest.fixture
def walkthrough(monkeypatch: pytest.MonkeyPatch) -> Iterator[ModuleType]:
    """The package imported in this process, for tests of one component."""
    monkeypatch.syspath_prepend(str(DIST))
    import reachflow_walkthrough

    yield reachflow_walkthrough
    for name in [m for m in sys.modules if m.startswith("reachflow_walkthrough")]:
        del sys.modules[name]


def copy_workcell(name: str, folder: Path) -> Path:
    """Runs write next to their workcell: use a copy, never the test data itself."""
    return Path(shutil.copy(DIST / name, folder / name))


def read_events(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


def run_cli(site: Path, workcell: Path) -> list[dict[str, Any]]:
    """``reachflow run WORKCELL --events run.jsonl``; the events it logged."""
    result = reachflow_cli(site, "run", workcell.name, "--events", "run.jsonl",
                           cwd=workcell.parent)
    assert result.returncode == 0, result.stdout + result.stderr
    return read_events(workcell.parent / "run.jsonl")


# ---------------------------------------------------------------------- the command line


def test_plugins_json_lists_one_type_of_each_kind(site: Path, tmp_path: Path) -> None:
    result = reachflow_cli(site, "plugins", "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    plugins = {p["name"]: p for p in json.loads(result.stdout)
               if p["distribution"] == "reachflow-walkthrough"}
    assert set(plugins) == {"walk", "walk-heading"}  # two entry points, loaded one by one
    walk, heading = plugins["walk"], plugins["walk-heading"]
    assert walk["error"] is None
    assert set(walk["component_types"]) == {
        "sensor:walk-between", "robot:walk-robot", "output:walk-stops", "sensor:walk-operator"
    }
    assert heading["error"] is None
    assert heading["component_types"] == ["predictor:walk-heading"]
    # Every type starts with the plugin's name: that is how a failed import is matched.
    for plugin in plugins.values():
        assert all(t.split(":")[1].startswith("walk-") for t in plugin["component_types"])


@pytest.mark.parametrize(
    "name",
    [
        "walk-bench.yaml",
        "walk-operator.yaml",
        "walk-heading.yaml",
    ],
)
def test_validate_accepts_the_example_workcells(site: Path, tmp_path: Path, name: str) -> None:
    copy_workcell(name, tmp_path)
    result = reachflow_cli(site, "validate", name, cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr


def test_every_example_workcell_is_tested() -> None:
    assert {p.name for p in DIST.glob("*.yaml")} == {
        "walk-bench.yaml", "walk-operator.yaml", "walk-heading.yaml"
    }


def test_the_operator_without_a_scene_is_a_located_services_error(
    site: Path, tmp_path: Path
) -> None:
    lines = (DIST / "walk-operator.yaml").read_text(encoding="utf-8").splitlines(keepends=True)
    kept = [line for line in lines if not line.startswith("robot:")]
    assert len(kept) == len(lines) - 1
    (tmp_path / "no-robot.yaml").write_text("".join(kept), encoding="utf-8")
    sensor_line = next(i for i, line in enumerate(kept, 1) if line.startswith("sensor:"))

    result = reachflow_cli(site, "validate", "no-robot.yaml", cwd=tmp_path)
    assert result.returncode == 2
    output = result.stdout + result.stderr
    assert "Traceback" not in output
    located = re.search(
        rf"no-robot\.yaml:{sensor_line}:\d+: sensor\.type: walk-operator needs RobotScene(.*)",
        output,
    )
    assert located, output
    assert "robot pybullet" in located.group(1)  # names the installed type that provides it


def test_bench_run_writes_one_row_per_pause_of_the_event_log(site: Path, tmp_path: Path) -> None:
    events = run_cli(site, copy_workcell("walk-bench.yaml", tmp_path))
    robot = [e for e in events if e["type"] == "robot"]
    came_to_rest = [
        e for previous, e in zip([{"state": None}, *robot], robot, strict=False)
        if e["state"] == "paused" and previous["state"] != "paused"
    ]
    with (tmp_path / "stops.csv").open(encoding="utf-8", newline="") as file:
        rows = list(csv.DictReader(file))
    assert came_to_rest, "the bench is meant to pause the robot; nothing to compare"
    assert [(r["target"], r["reason"]) for r in rows] == [
        (e["target"], e["reason"]) for e in came_to_rest
    ]
    assert [float(r["t"]) for r in rows] == pytest.approx([e["t"] for e in came_to_rest])

    summary = events[-1]
    assert summary["type"] == "summary"
    # The robot's figure: every pause() the supervisor called, the shutdown's included.
    stopping = [
        e for previous, e in zip([{"state": None}, *robot], robot, strict=False)
        if e["state"] == "stopping" and previous["state"] != "stopping"
    ]
    assert summary["walk_robot_pauses"] == len(stopping)
    # The sensor's figures: what it delivered, and the area events its observe() got.
    entries = [e for e in events if e["type"] == "area" and e["area"] is not None]
    assert summary["walk_visits_seen"] == len(entries) > 0
    assert summary["walk_samples"] == summary["samples"]
    assert summary["walk_lost"] == summary["lost_samples"] > 0
    [ended] = [e for e in events if e["type"] == "sensor"]
    assert ended["status"] == "ended"


def test_operator_run_takes_and_places_products(site: Path, tmp_path: Path) -> None:
    pytest.importorskip("pybullet")
    workcell = copy_workcell("walk-operator.yaml", tmp_path)
    events = run_cli(site, workcell)
    summary = events[-1]
    assert summary["type"] == "summary" and summary["ended_by"] == "data ended"
    # The task counts a product as inspected only after it saw the take and the place.
    assert summary["products_inspected"] >= 1
    data = yaml.safe_load(workcell.read_text(encoding="utf-8"))
    slots = data["critical_map"]
    in_areas = {slots[s["in"]] for s in data["task"]["stations"]}
    out_areas = {slots[s["out"]] for s in data["task"]["stations"]}
    entered = {e["area"] for e in events if e["type"] == "area" and e["area"] is not None}
    assert "N" in entered and entered & in_areas and entered & out_areas
    assert summary["duration_s"] >= 0.9 * data["sensor"]["duration_s"]


def test_heading_method_predicts_without_learning(site: Path, tmp_path: Path) -> None:
    events = run_cli(site, copy_workcell("walk-heading.yaml", tmp_path))
    summary = events[-1]
    assert summary["method"] == "walk-heading"
    assert summary["library_classes"] == 0
    named = [e for e in events if e["type"] == "prediction" and e["target"] is not None]
    assert named and all(e["target"] != e["origin"] for e in named)
    assert summary["in_time_rate"] > 0


def test_heading_options_get_located_errors(site: Path, tmp_path: Path) -> None:
    path = copy_workcell("walk-heading.yaml", tmp_path)
    path.write_text(path.read_text().replace("margin_deg: 15", "margin_deg: -1"))
    result = reachflow_cli(site, "validate", path.name, cwd=tmp_path)
    assert result.returncode == 2
    assert re.search(r"walk-heading\.yaml:\d+:\d+: prediction\.options\.margin_deg: ",
                     result.stdout + result.stderr)


# ---------------------------------------------------------------------- contracts, in-process


def make_context(tmp_path: Path, module: ModuleType, clock: SimulatedClock, name: str,
                 yaml_path: str, services: ServiceDirectory | None = None) -> ComponentContext:
    """A component's context in the example workcell ``name``, without a run."""
    host = load_host()  # the installed plugins (pybullet), and the walkthrough
    host.register(module, name="walk")
    workcell = load_workcell(copy_workcell(name, tmp_path), host)
    return ComponentContext(workcell, clock, lambda *a, **k: {}, yaml_path,
                            services or ServiceDirectory())


def test_walk_robot_keeps_the_backend_contract(tmp_path: Path, walkthrough: ModuleType) -> None:
    from reachflow_walkthrough.robot import WalkRobot

    clock = SimulatedClock()
    context = make_context(tmp_path, walkthrough, clock, "walk-bench.yaml", "robot")
    robot = WalkRobot({"segment_s": 1.0, "stop_s": 0.2}, context)
    seen: list[RobotStatus] = []
    robot.set_listener(seen.append)
    robot.open()

    robot.execute("to_q1", ["home", "q1"])
    assert [s.state for s in seen] == ["moving"]  # nothing completes inside execute()
    clock.advance_to(1.5)
    assert robot.status() == RobotStatus("moving", "q1", "to_q1")
    robot.pause()
    assert seen[-1].state == "stopping"
    clock.advance_to(1.7)
    assert seen[-1].state == "paused"
    clock.advance_to(60.0)
    assert seen[-1].state == "paused"  # never resumes by itself
    robot.resume()
    assert seen[-1] == RobotStatus("moving", "q1", "to_q1")  # the same target
    clock.advance_to(60.49)
    assert seen[-1].state == "moving"  # 0.5 s of the segment were left
    clock.advance_to(60.51)
    assert seen[-1] == RobotStatus("idle", reason="at q1")
    assert all(a != b for a, b in itertools.pairwise(seen))  # only changes


class FakeScene:
    """A RobotScene that records where the hand was put, and when."""

    def __init__(self, clock: SimulatedClock) -> None:
        self.clock = clock
        self.hand: list[tuple[float, Any]] = []

    def add_hand(self, radius_m: float, rgb: Any = (0, 0, 0)) -> None:
        self.radius_m = radius_m

    def set_hand(self, position: Any) -> None:
        self.hand.append((self.clock.now(), position))

    def status(self) -> RobotStatus:
        return RobotStatus("idle")

    destination = None
    motion_number = 0


class FakeStation:
    """Station 1 of walk-operator.yaml, with a product waiting in its in slot."""

    number, in_state, out_state, in_area, out_area = 1, "qc1_in", "qc1_out", "QC1_in", "QC1_out"
    inspect_s, in_slot, inspecting_since, out_slot, free = 1.0, True, None, False, False


class FakeTask:
    stations = (FakeStation(),)


def test_walk_operator_closes_the_loop_on_the_run_clock(
    tmp_path: Path, walkthrough: ModuleType
) -> None:
    from reachflow_walkthrough.operator import WalkOperator

    clock = SimulatedClock()
    scene, services = FakeScene(clock), ServiceDirectory()
    services.register(RobotScene, scene, "robot")
    services.register(TaskView, FakeTask(), "task")
    context = make_context(tmp_path, walkthrough, clock, "walk-operator.yaml", "sensor", services)
    operator = WalkOperator({"duration_s": 6.0, "dropout": {"fraction": 0.3}}, context)
    operator.open()
    operator.start()
    ticks: list[float] = []
    clock.call_every(0.01, lambda: ticks.append(clock.now()), start=0.0)  # a robot's steps

    samples = []
    for sample in operator.samples():
        # Closed loop: the clock is at the sample's time when it arrives, so every timer
        # due up to then (the robot's, the hand's) has fired.
        assert clock.now() == sample.t
        assert ticks[-1] <= sample.t < ticks[-1] + 0.01 + 1e-9
        samples.append(sample)
    assert samples[-1].t <= 6.0
    assert any(s.position is None for s in samples)  # dropouts are yielded, not skipped
    hand_times = [t for t, _ in scene.hand]
    assert hand_times == sorted(hand_times) and len(hand_times) > len(samples)
    area = context.workcell.areas["QC1_in"]
    assert any(area.contains(position) for _, position in scene.hand)  # went for the product


# ---------------------------------------------------------------------- the docs


def walkthrough_section() -> str:
    text = GUIDE.read_text(encoding="utf-8")
    start = text.index(SECTION)
    end = text.index("\n## ", start + len(SECTION))
    assert text[end:].startswith(f"\n{NEXT_SECTION}"), "the section moved"
    return text[start:end]


def named_blocks() -> dict[str, str]:
    """Code blocks of the section whose first line names a file: ``# NAME``."""
    blocks = re.findall(r"^```[a-z]*\n(.*?)^```$", walkthrough_section(), re.S | re.M)
    named = {}
    for block in blocks:
        first = block.split("\n", 1)[0]
        match = re.fullmatch(r"# (\S+\.(?:py|toml|yaml))", first)
        if match:
            assert match.group(1) not in named, f"{match.group(1)} is shown twice"
            named[match.group(1)] = block
    return named


def distribution_files() -> list[str]:
    files = [p.relative_to(DIST).as_posix() for p in DIST.rglob("*")
             if p.is_file() and "__pycache__" not in p.parts]
    return sorted(files)


def test_the_docs_show_every_file_of_the_distribution() -> None:
    assert sorted(named_blocks()) == distribution_files()


@pytest.mark.parametrize("name", distribution_files())
def test_each_file_shown_in_the_docs_is_the_file_tested(name: str) -> None:
    assert named_blocks()[name] == (DIST / name).read_text(encoding="utf-8")


def test_the_distribution_imports_only_the_public_api() -> None:
    allowed = re.compile(r"(reachflow\.api|reachflow_walkthrough(\.\w+)?)$")
    for path in (DIST / "reachflow_walkthrough").glob("*.py"):
        text = path.read_text(encoding="utf-8")
        for module in re.findall(r"^\s*(?:from|import) (reachflow\S*)", text, re.M):
            if module == "reachflow":
                assert "from reachflow import hookimpl" in text
                continue
            assert allowed.match(module), f"{path.name} imports {module}"
        assert "options_schema" not in text, f"{path.name}: declare Settings instead"
