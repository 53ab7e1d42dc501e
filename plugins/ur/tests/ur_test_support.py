"""Helpers for the ur plugin's tests: a workcell in memory, a robot on a clock, waiting."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from reachflow_ur.fake.process import FakeController
from reachflow_ur.robot import UrRobot

from reachflow.clock import Clock, WallClock
from reachflow.components import ComponentContext, RobotStatus
from reachflow.workcell.model import ComponentConfig, Workcell

HOME = (0.0, -1.571, 1.571, -1.571, -1.571, 0.0)
QC1_IN = (0.6, -1.2, 1.8, -2.1, -1.571, 0.0)
QC2_IN = (-0.6, -1.2, 1.8, -2.1, -1.571, 0.0)
JOINT_STATES = {"home": HOME, "qc1_in": QC1_IN, "qc2_in": QC2_IN}
"""Index order for the target register: home 0, qc1_in 1, qc2_in 2."""


def workcell(**fields: Any) -> Workcell:
    base: dict[str, Any] = {
        "path": None,
        "name": "ur-test",
        "sensor": ComponentConfig("replay", {}, "sensor"),
        "areas": {},
        "joint_states": dict(JOINT_STATES),
        "critical_map": {"qc1_in": "QC1_in", "qc2_in": "QC2_in"},
    }
    base.update(fields)
    return Workcell(**base)


class Recorder:
    """Collects events and robot statuses as the run would deliver them."""

    def __init__(self, clock: Clock) -> None:
        self.clock = clock
        self.events: list[dict[str, Any]] = []
        self.statuses: list[RobotStatus] = []

    def emit(self, type: str, **fields: Any) -> dict[str, Any]:
        event = {"t": self.clock.now(), "type": type, **fields}
        self.events.append(event)
        return event

    def warnings(self) -> list[str]:
        return [e["message"] for e in self.events if e["type"] == "warning"]

    def states(self) -> list[str]:
        return [s.state for s in self.statuses]


def make_robot(
    options: Mapping[str, Any],
    *,
    cls: type[UrRobot] = UrRobot,
    clock: Clock | None = None,
    cell: Workcell | None = None,
) -> tuple[UrRobot, Recorder]:
    clock = clock or WallClock()
    recorder = Recorder(clock)
    robot = cls(dict(options), ComponentContext(cell or workcell(), clock, recorder.emit, "robot"))
    robot.set_listener(recorder.statuses.append)
    return robot, recorder


def run_until(clock: Clock, predicate: Callable[[], bool], timeout_s: float,
              step_s: float = 0.005) -> bool:
    """Advance ``clock`` (firing its timers) until ``predicate()`` or ``timeout_s`` passed."""
    end = clock.now() + timeout_s
    while clock.now() < end:
        if predicate():
            return True
        clock.advance_to(clock.now() + step_s)
    return predicate()


def start_fake(started: list[FakeController], config: Mapping[str, Any]) -> FakeController:
    fake = FakeController(dict(config))
    started.append(fake)
    fake.start()
    return fake


def program(waypoints: list[tuple[float, ...]], targets: list[int] | None = None,
            **extra: Any) -> dict[str, Any]:
    """A fake pendant program over ``waypoints``; the register gets ``targets``."""
    config: dict[str, Any] = {"waypoints": [list(w) for w in waypoints], **extra}
    if targets is not None:
        config["targets"] = targets
    return config


SHUTTLE_REGISTER = 12


def shuttle() -> dict[str, Any]:
    """Home -> qc1_in -> home ...; register 12 says 1 (qc1_in) or 0 (home) before each move."""
    return program([QC1_IN, HOME], targets=[1, 0], register=SHUTTLE_REGISTER, autoplay=True,
                   speed_rad_s=0.5, dwell_s=0.3)


class opened:
    """``with opened(robot):`` opens and starts it, and always stops and closes it."""

    def __init__(self, robot: UrRobot) -> None:
        self.robot = robot

    def __enter__(self) -> UrRobot:
        self.robot.open()
        try:
            self.robot.start()
        except BaseException:
            self.robot.close()
            raise
        return self.robot

    def __exit__(self, *exc: object) -> None:
        try:
            self.robot.stop()
        finally:
            self.robot.close()


def commands_after(fake: FakeController, after_ns: int) -> list[str]:
    return [line for t, line in fake.commands() if t > after_ns]
