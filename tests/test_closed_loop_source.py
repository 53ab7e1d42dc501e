"""The closed-loop source contract: a source that advances the simulated clock itself.

A simulated operator reacts to the robot, so before it computes the sample at ``t`` it
advances the run's clock to ``t`` (the robot's simulation then has run up to that
instant) and yields the sample; the run's own advance to ``t`` is a no-op. Every event
a timer made by then precedes that sample's ``hand`` event, and the source sees the
scene as it is at ``t``.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.clock import SimulatedClock
from reachflow.components import Output, Robot, RobotStatus, Source
from reachflow.geometry import Area
from reachflow.host import load_host
from reachflow.run import Run
from reachflow.samples import HandSample
from reachflow.settings import Settings, option
from reachflow.workcell.model import ComponentConfig, Workcell

SAMPLE_TIMES = (0.13, 0.27, 0.41, 0.55)


class TickingRobot(Robot):
    """A robot whose simulation steps every 0.05 s on the run's clock."""

    type_name = "ticking"

    def start(self) -> None:
        self.steps = 0
        self.context.clock.call_every(0.05, self._step)

    def _step(self) -> None:
        self.steps += 1
        self.context.emit("warning", message=f"step {self.steps}")

    def execute(self, motion, waypoints):
        pass

    def pause(self):
        pass

    def resume(self):
        pass

    def status(self):
        return RobotStatus("idle")


class ClosedLoop(Source):
    """Advances the clock to each sample's time, then reads the robot's step count."""

    type_name = "closed-loop"

    class Settings(Settings):
        lead_s: float = option(0.0, description="Unused; a source needs no options.")

    seen: list[tuple[float, float, int]] = []

    def make_clock(self):
        return SimulatedClock()

    def samples(self):
        robot = ClosedLoop.robot
        for t in SAMPLE_TIMES:
            self.context.clock.advance_to(t)
            ClosedLoop.seen.append((t, self.context.clock.now(), robot.steps))
            yield HandSample(t, (0.0, 0.0, 0.8))


class Log(Output):
    type_name = "closed-loop-log"
    events: list[dict] = []

    @hookimpl
    def reachflow_event(self, event):
        Log.events.append(event)


class Plugin:
    @hookimpl
    def reachflow_component_types(self):
        return [TickingRobot, ClosedLoop, Log]


def test_a_closed_loop_source_sees_the_scene_at_each_samples_time(monkeypatch):
    host = load_host(autoload=False)
    host.register(Plugin(), name="closed-loop")
    Log.events, ClosedLoop.seen = [], []
    original_start = TickingRobot.start

    def start(self):
        original_start(self)
        ClosedLoop.robot = self

    monkeypatch.setattr(TickingRobot, "start", start)
    workcell = Workcell(
        path=None,
        name="closed-loop",
        sensor=ComponentConfig("closed-loop", {}, "sensor"),
        areas={"A": Area("A", (0.0, 0.0, 0.8), 0.05, 0.1)},
        robot=ComponentConfig("ticking", {}, "robot"),
        joint_states={"home": (0.0,) * 6},
        outputs=(ComponentConfig("closed-loop-log", {}, "outputs[0]"),),
    )
    Run(workcell, host).execute()
    # at each sample the clock is at the sample's time and every 0.05 s step due by then
    # has run (0.13 -> steps at 0.05, 0.10: 2; 0.27 -> 5; 0.41 -> 8; 0.55 -> 11)
    assert [(t, now) for t, now, _ in ClosedLoop.seen] == [(t, t) for t in SAMPLE_TIMES]
    assert [steps for _, _, steps in ClosedLoop.seen] == [int(t / 0.05) for t in SAMPLE_TIMES]
    # in the event stream, every step made by then precedes the sample's hand event
    order = [(e["type"], e["t"]) for e in Log.events if e["type"] in ("hand", "warning")]
    for t in SAMPLE_TIMES:
        hand = order.index(("hand", t))
        steps_before = [s for s in order[:hand] if s[0] == "warning"]
        assert len(steps_before) == int(t / 0.05)
