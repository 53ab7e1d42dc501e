"""The supervisor's distance-guard hook: stop, slow, resume, lost hand, on a kinematic arm.

The guard sees a fixed capsule (the arm's surface, from a stub geometry) and the hand
positions the test emits; the robot is the kinematic one, so the speed scale it is given
shows in its joint velocities.
"""

from __future__ import annotations

import pytest
from test_supervisor import ListTask, make_workcell

from reachflow.builtins.kinematic import KinematicRobot
from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext
from reachflow.events import EventBus
from reachflow.separation import SeparationGuard, SeparationSettings
from reachflow.supervisor import RobotSupervisor


class Surface:
    """A capsule from (0, 0, 1) to (0.5, 0, 1) of radius 0.05: the arm, standing still."""

    def joints(self):
        return []

    def arm_capsules(self):
        return [((0.0, 0.0, 1.0), (0.5, 0.0, 1.0), 0.05)]


def hand(distance: float) -> list[float]:
    return [0.25, distance + 0.05, 1.0]


class GuardHarness:
    def __init__(self, *, act: bool = False) -> None:
        self.workcell = make_workcell()
        self.clock = SimulatedClock()
        self.bus = EventBus(self.clock)
        self.events: list[dict] = []
        self.bus.subscribe(lambda record: self.events.append(record.as_dict()))
        context = ComponentContext(self.workcell, self.clock, self.bus.emit, "robot")
        self.robot = KinematicRobot({"speed": 1.0}, context)
        self.robot.open()
        self.robot.start()
        guard = SeparationGuard(SeparationSettings(), Surface(), resume_after_s=1.0,
                                hand_lost_s=0.5, now=0.0)
        self.supervisor = RobotSupervisor(
            self.workcell, self.robot, ListTask({}, context, ("to_qc1",) * 5), self.clock,
            self.bus.emit, act_on_predictions=act, guard=guard,
        )
        self.bus.subscribe(self.supervisor.observe)
        self.supervisor.start()

    def walk(self, distances, period: float = 1 / 30) -> None:
        for d in distances:
            self.clock.advance_to(self.clock.now() + period)
            self.bus.emit("hand", position=None if d is None else hand(d), confidence=1.0)

    def of(self, type: str) -> list[dict]:
        return [e for e in self.events if e["type"] == type]


def test_a_hand_walking_in_slows_the_arm_and_one_too_close_stops_it() -> None:
    h = GuardHarness()
    h.walk([1.8] * 3)
    assert h.robot.status().state == "moving" and h.robot.speed_scale == 1.0
    h.walk([1.8 - 0.053 * i for i in range(1, 27)])  # in to 0.42 m at 1.6 m/s
    speeds = h.of("speed")
    assert speeds and [e["scale"] for e in speeds] == sorted(
        (e["scale"] for e in speeds), reverse=True)
    assert h.robot.speed_scale == speeds[-1]["scale"] == pytest.approx(0.1)
    assert h.robot.status().state == "moving"  # slowed, never stopped on the way in
    assert len(speeds) < 26  # one event per step of the scale, not per sample
    h.walk([0.25])
    stopped = h.of("robot")[-1]
    assert stopped["state"] == "stopping" and stopped["reason"] == "separation 0.25 m < 0.33 m"
    h.walk([0.25] * 10)  # the reason is the stop's, not rewritten per sample
    reasons = [e["reason"] for e in h.of("robot") if e["state"] in ("stopping", "paused")]
    assert set(reasons) == {"separation 0.25 m < 0.33 m"}
    figures = h.supervisor.figures()
    assert figures["guard_stops"] == 1 and figures["stops"] == 0
    # Back out: resumed after resume_after_s at the slowest scale, then faster.
    h.walk([1.0] * 29)
    assert h.robot.status().state in ("stopping", "paused")
    h.walk([1.0] * 3)
    assert h.robot.status().state == "moving"
    assert h.robot.speed_scale > 0.1
    assert figures["guard"] == "distance"


def test_a_silent_sensor_stops_the_arm_after_hand_lost_s() -> None:
    h = GuardHarness()
    h.walk([1.8] * 3)
    assert h.robot.status().state == "moving"
    h.clock.advance_to(h.clock.now() + 0.6)  # no hand events at all
    last = h.of("robot")[-1]
    assert last["state"] in ("stopping", "paused")
    assert last["reason"] == "hand lost: no hand data for 0.5 s"


def test_no_new_motion_starts_while_the_guard_holds() -> None:
    h = GuardHarness()
    h.walk([0.2])
    h.clock.advance_to(5.0)  # the first motion would long be over
    h.walk([0.2] * 3)
    assert h.supervisor.figures()["motions_completed"] == 0
    assert h.of("robot")[-1]["reason"].startswith(("separation", "hand lost"))
