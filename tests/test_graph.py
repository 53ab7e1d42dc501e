"""The run graph describes itself, and what it describes is what a run builds.

Walking the graph of every example workcell: every stream a stage consumes is produced
by some stage, every stream a stage produces is consumed (nothing dangles), and every
service a stage needs is provided. The services check catches a missing or doubled
provider at validation, with the file, line and key.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from reachflow import hookimpl
from reachflow.cli import main
from reachflow.components import Output, Task
from reachflow.graph import RunGraph, RunOptions, describe
from reachflow.host import load_host
from reachflow.services import HoldView, TaskView
from reachflow.workcell import check_workcell, load_workcell

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "workcells").rglob("*.yaml"))


def _walk(nodes):
    produced = {s for n in nodes for s in n.produces}
    consumed = {s for n in nodes for s in n.consumes}
    events_emitted = {s for s in produced if s.startswith("event:")}
    return produced, consumed, events_emitted


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_every_stream_of_an_example_workcell_has_a_producer_and_a_consumer(path: Path):
    host = load_host()
    nodes = describe(load_workcell(path, host), host)
    produced, consumed, emitted = _walk(nodes)
    for node in nodes:
        for stream in node.consumes:
            if stream == "event:*":
                continue
            assert stream in produced, f"{node.name} consumes {stream!r}, which nothing produces"
        for service in node.needs:
            assert any(service in n.provides for n in nodes), f"{node.name} needs {service}"
    data = {s for s in produced if not s.startswith("event:")} - {"verdicts"}
    assert data <= consumed, f"produced but never consumed: {sorted(data - consumed)}"
    assert "event:prediction" in emitted and "event:summary" in emitted
    # a hand sample meets the sensor first and the outputs last
    assert nodes[0].name == "sensor"
    names = [n.name for n in nodes]
    assert names.index("tracker") < names.index("predictor") < names.index("supervisor")


def test_a_frame_sensor_gets_a_pose_model_and_the_localizer():
    host = load_host()
    names = [n.name for n in describe(load_workcell(ROOT / "workcells/kinect.yaml", host), host)]
    assert names[:4] == ["sensor", "pose_model", "localizer", "tracker"]


def test_the_built_graph_has_the_components_the_description_names(tmp_path: Path):
    host = load_host()
    workcell = load_workcell(ROOT / "workcells" / "quality-control-sim.yaml", host)
    described = {n.name: n for n in describe(workcell, host)}
    with RunGraph(workcell, host, RunOptions(use_library_file=False)) as graph:
        graph.build()
        built = {c.context.yaml_path: c for c in graph._components}
        assert set(built) == {"sensor", "robot", "task", "outputs[0]", "outputs[1]"}
        assert set(built) <= set(described)
        for name, component in built.items():
            assert described[name].type == type(component).type_name
        # the services the operator needs resolve to the components that provide them
        assert graph.services.find(TaskView) is built["task"]
        assert graph.services.find(HoldView) is graph.supervisor
        # the prediction method weighs the task's belief of the next target
        assert graph.predictor is not None and graph.predictor.belief is built["task"]
        assert graph.services.providers()["RobotScene"] == "robot"


def test_graph_command_prints_text_json_and_dot(capsys):
    demo = str(ROOT / "workcells" / "demo.yaml")
    assert main(["graph", demo]) == 0
    text = capsys.readouterr().out
    assert text.startswith("run graph of 'qc-bench-demo'")
    assert "task: quality-control" in text and "provides  TaskView" in text
    assert "TargetBelief" in text
    assert main(["graph", demo, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [n["name"] for n in data["nodes"]][:2] == ["sensor", "tracker"]
    assert main(["graph", demo, "--format", "dot"]) == 0
    dot = capsys.readouterr().out
    assert dot.startswith('digraph "qc-bench-demo"') and dot.rstrip().endswith("}")
    assert '"predictor" -> "tracker" [label="decisions"]' in dot
    assert 'bus -> "supervisor"' in dot


BENCH = """\
reachflow: 1
name: services
sensor: {{type: replay, positions: none.csv}}
areas:
  N: {{center: [0.3, 0.0, 0.8], radius: 0.08, height: 0.1}}
{extra}
"""


def test_a_need_nobody_provides_is_a_located_error(tmp_path: Path):
    path = tmp_path / "wc.yaml"
    path.write_text(BENCH.format(extra="").replace("replay, positions: none.csv",
                                                   "pybullet-operator, duration_s: 1"))
    result = check_workcell(path, load_host())
    assert result.workcell is None
    messages = [d.format() for d in result.errors]
    assert any(
        m.startswith(f"{path}:3:16: sensor.type: pybullet-operator needs TaskView")
        and "add task: {type: quality-control" in m
        for m in messages
    ), messages


class _ClaimsTasks(Output):
    """An output that also claims to be the bench's task view: a second provider."""

    type_name = "claims-tasks"
    provides = (TaskView,)


class _PlainTask(Task):
    type_name = "plain-task"
    provides = (HoldView,)  # the run provides it already

    def next_motion(self, now):
        return None


class _Plugin:
    @hookimpl
    def reachflow_component_types(self):
        return [_ClaimsTasks, _PlainTask]


def test_a_service_provided_twice_is_a_located_error(tmp_path: Path):
    host = load_host()
    host.register(_Plugin(), name="doubles")
    extra = (
        "joint_states: {home: [0, 0, 0, 0, 0, 0]}\n"
        "robot: {type: kinematic}\n"
        "task: {type: plain-task}\n"
        "outputs:\n  - {type: claims-tasks}\n  - {type: claims-tasks}\n"
    )
    path = tmp_path / "wc.yaml"
    path.write_text(BENCH.format(extra=extra))
    messages = [d.format() for d in check_workcell(path, host).errors]
    assert any("outputs[1].type: TaskView is provided by outputs[0] (claims-tasks) already"
               in m for m in messages), messages
    assert any("task.type: HoldView is provided by the run itself already" in m
               for m in messages), messages


class _AreaWatcher(Output):
    """An output that also follows `area` events as typed records."""

    type_name = "area-watcher"
    consumes = ("area",)
    seen: list = []

    def observe(self, event):
        _AreaWatcher.seen.append(event)

    def figures(self):
        return {"area_watcher_seen": len(_AreaWatcher.seen), "reaches": -1}


class _Watchers:
    @hookimpl
    def reachflow_component_types(self):
        return [_AreaWatcher]


def test_any_component_that_declares_consumes_gets_typed_records(tmp_path: Path):
    from reachflow.event_records import AreaEvent
    from reachflow.run import Run
    from reachflow.testing import write_bench_workcell

    host = load_host()
    host.register(_Watchers(), name="watchers")
    _AreaWatcher.seen = []
    path = write_bench_workcell(tmp_path, outputs="  - {type: area-watcher}\n")
    summary = Run(load_workcell(path, host), host).execute()
    assert _AreaWatcher.seen and all(isinstance(e, AreaEvent) for e in _AreaWatcher.seen)
    entries = [e for e in _AreaWatcher.seen if e.area is not None]
    assert len(entries) >= summary["reaches"]
    # an output's figures reach the summary, but never replace the core's
    assert summary["area_watcher_seen"] == len(_AreaWatcher.seen)
    assert summary["reaches"] >= 1
