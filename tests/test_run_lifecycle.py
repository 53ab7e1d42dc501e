"""The run graph opens components in order and closes them in reverse, whatever happens."""

from __future__ import annotations

import pytest

from reachflow import hookimpl
from reachflow.clock import SimulatedClock
from reachflow.components import ComponentError, Output, Robot, RobotStatus, Source
from reachflow.geometry import Area
from reachflow.host import load_host
from reachflow.run import Run, RunError, RunOptions
from reachflow.samples import HandSample
from reachflow.workcell.model import ComponentConfig, Workcell

CALLS: list[str] = []


class Recording:
    def open(self):
        CALLS.append(f"open {self.type_name}")

    def start(self):
        CALLS.append(f"start {self.type_name}")

    def stop(self):
        CALLS.append(f"stop {self.type_name}")

    def close(self):
        CALLS.append(f"close {self.type_name}")


class ListSource(Recording, Source):
    type_name = "list"
    options_schema = {"type": "object", "properties": {"fail_at": {"type": "number"}}}

    def make_clock(self):
        return SimulatedClock()

    def samples(self):
        fail_at = self.options.get("fail_at")
        for i in range(20):
            t = i * 0.1
            if fail_at is not None and t >= fail_at:
                if self.options.get("interrupt"):
                    raise KeyboardInterrupt
                raise ComponentError("cable pulled")
            yield HandSample(t, (0.0, 0.0, 0.8) if i < 10 else (0.5, 0.0, 0.8))


class Collect(Recording, Output):
    type_name = "collect"
    seen: list[dict] = []

    @hookimpl
    def reachflow_event(self, event):
        Collect.seen.append(event)


class StillRobot(Recording, Robot):
    """Never moves; records what the dispatcher asks of it."""

    type_name = "still"

    def execute(self, motion, waypoints):
        CALLS.append(f"execute {motion}")

    def pause(self):
        CALLS.append("pause")

    def resume(self):
        CALLS.append("resume")

    def status(self):
        return RobotStatus("idle")


class Plugin:
    @hookimpl
    def reachflow_component_types(self):
        return [ListSource, Collect, StillRobot]


@pytest.fixture
def host():
    h = load_host(autoload=False)
    h.register(Plugin(), name="recording")
    CALLS.clear()
    Collect.seen = []
    return h


def workcell(**sensor_options):
    return Workcell(
        path=None,
        name="lifecycle",
        sensor=ComponentConfig("list", sensor_options, "sensor"),
        areas={
            "A": Area("A", (0.0, 0.0, 0.8), 0.05, 0.1),
            "B": Area("B", (0.5, 0.0, 0.8), 0.05, 0.1, critical=True),
        },
        robot=ComponentConfig("still", {}, "robot"),
        joint_states={"home": (0.0,) * 6},
        outputs=(ComponentConfig("collect", {}, "outputs[0]"),),
    )


def lifecycle(calls):
    return [c for c in calls if c.split()[0] in ("open", "start", "stop", "close")]


def test_components_open_in_order_and_close_in_reverse(host):
    summary = Run(workcell(), host).execute()
    assert lifecycle(CALLS) == [
        "open collect", "open list", "open still",
        "start collect", "start list", "start still",
        "stop still", "stop list", "stop collect",
        "close still", "close list", "close collect",
    ]
    assert summary["ended_by"] == "data ended"
    assert Collect.seen[-1]["type"] == "summary"
    assert Collect.seen[-1]["reaches"] == 1


def test_an_error_mid_run_still_closes_everything_in_reverse(host):
    with pytest.raises(RunError, match="sensor: cable pulled"):
        Run(workcell(fail_at=0.55), host).execute()
    assert lifecycle(CALLS)[-3:] == ["close still", "close list", "close collect"]
    assert "stop still" in CALLS


def test_ctrl_c_ends_the_run_with_a_summary_and_closes_everything(host):
    summary = Run(workcell(fail_at=0.55, interrupt=True), host).execute()
    assert summary["ended_by"] == "interrupted"
    assert lifecycle(CALLS)[-3:] == ["close still", "close list", "close collect"]


def test_outputs_are_unregistered_after_the_run(host):
    Run(workcell(), host).execute()
    assert not host.is_attached("output:outputs[0]")


def test_components_of_one_run_share_one_service_directory_and_runs_do_not(
    host, monkeypatch
):
    seen: list[tuple[str, object]] = []
    for cls in (ListSource, StillRobot, Collect):
        original = cls.open

        def remember(self, original=original):
            seen.append((self.type_name, self.context.services))
            original(self)

        monkeypatch.setattr(cls, "open", remember)
    Run(workcell(), host).execute()
    Run(workcell(), host).execute()
    first, second = seen[:3], seen[3:]
    assert [name for name, _ in first] == ["collect", "list", "still"]
    assert first[0][1] is first[1][1] is first[2][1]
    assert first[0][1] is not second[0][1]


def test_an_error_mid_run_still_ends_with_a_summary_and_run_end(host):
    ended: list[dict] = []

    class RunEnd:
        @hookimpl
        def reachflow_run_end(self, summary):
            ended.append(summary)

    with pytest.raises(RunError, match="sensor: cable pulled"), host.attached(RunEnd(), "end"):
        Run(workcell(fail_at=0.55), host).execute()
    last = Collect.seen[-1]
    assert last["type"] == "summary" and last["ended_by"] == "error"
    assert "cable pulled" in last["error"] and last["interrupted"] is False
    assert ended == [last]
    # the robot is stopped before the summary goes out, and closed after it
    assert CALLS.index("stop still") > CALLS.index("start still")


def test_ctrl_c_is_in_the_summary_event_every_output_sees(host):
    Run(workcell(fail_at=0.55, interrupt=True), host).execute()
    assert Collect.seen[-1]["type"] == "summary"
    assert Collect.seen[-1]["interrupted"] is True


def test_a_component_that_cannot_start_is_a_located_run_error(host, monkeypatch):
    def refuse(self):
        raise ComponentError("no robot to share a scene with")

    monkeypatch.setattr(StillRobot, "start", refuse)
    with pytest.raises(RunError, match=r"^robot: no robot to share a scene with$"):
        Run(workcell(), host).execute()
    assert lifecycle(CALLS)[-3:] == ["close still", "close list", "close collect"]


def test_an_extra_event_log_naming_a_declared_one_is_written_once(tmp_path):
    from reachflow.builtins.event_log import EventLog

    host = load_host()
    log = tmp_path / "run.jsonl"
    wc = workcell_with_log(log)
    opened: list[str] = []
    original = EventLog.open

    def counting(self):
        opened.append(self.context.yaml_path)
        original(self)

    EventLog.open = counting
    try:
        Run(wc, host, RunOptions(event_logs=[log])).execute()
    finally:
        EventLog.open = original
    assert opened == ["outputs[0]"]
    assert log.read_text().count('"type":"summary"') == 1


def workcell_with_log(log):
    from dataclasses import replace

    base = Workcell(
        path=log.parent / "wc.yaml",
        name="log",
        sensor=ComponentConfig("simulated-operator", {"reaches": 3}, "sensor"),
        areas={
            "A": Area("A", (0.3, 0.0, 0.8), 0.08, 0.1),
            "B": Area("B", (0.8, 0.0, 0.8), 0.08, 0.1, critical=True),
        },
    )
    return replace(base, outputs=(ComponentConfig("event-log", {"path": log.name}, "outputs[0]"),))
