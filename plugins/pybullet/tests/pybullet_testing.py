"""Helpers for the pybullet robot tests: a robot on a simulated clock that records events."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any

from reachflow_pybullet import PyBulletRobot

from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, RobotStatus
from reachflow.workcell.model import ComponentConfig, Workcell


class Recorder:
    """Collects what a robot emits (events) and reports (statuses), with their times."""

    def __init__(self, clock: SimulatedClock) -> None:
        self.clock = clock
        self.events: list[dict[str, Any]] = []
        self.statuses: list[tuple[float, RobotStatus]] = []

    def emit(self, type: str, **fields: Any) -> dict[str, Any]:
        event = {"t": self.clock.now(), "type": type, **fields}
        self.events.append(event)
        return event

    def status(self, status: RobotStatus) -> None:
        self.statuses.append((self.clock.now(), status))

    def first(self, state: str, after: float = -1.0) -> float:
        return next(t for t, s in self.statuses if s.state == state and t > after)


@contextmanager
def pybullet_robot(
    joint_states: Mapping[str, Sequence[float]], **options: Any
) -> Iterator[tuple[PyBulletRobot, SimulatedClock, Recorder]]:
    """An open, started ``pybullet`` robot at the first joint state; closed afterwards."""
    workcell = Workcell(
        path=None,
        name="pybullet-test",
        sensor=ComponentConfig("replay", {}, "sensor"),
        areas={},
        joint_states={k: tuple(v) for k, v in joint_states.items()},
    )
    clock = SimulatedClock()
    recorder = Recorder(clock)
    context = ComponentContext(workcell, clock, recorder.emit, "robot")
    robot = PyBulletRobot({"speed": 1.0, **options}, context)
    robot.set_listener(recorder.status)
    try:
        robot.open()
        robot.start()
        yield robot, clock, recorder
    finally:
        robot.stop()
        robot.close()
