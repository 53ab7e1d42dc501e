"""drive mode through its MotionBackend protocol, on a simulated arm and simulated time.

The simulated arm moves at the commanded leading-axis speed, stops at the commanded
deceleration, and reports state the way the RTDE receive link would, so these tests
exercise the real UrRobot and DriveMode code (and the real dispatcher) without a
controller.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from reachflow_ur.fake.kinematics import tcp_pose
from reachflow_ur.robot import UrRobot
from reachflow_ur.rtde_state import PLAYING, RtdeSample
from ur_test_support import HOME, QC1_IN, QC2_IN, make_robot, run_until, workcell

from reachflow.clock import SimulatedClock
from reachflow.components import MotionRequest, Task
from reachflow.event_records import event_from_dict
from reachflow.supervisor import RobotSupervisor
from reachflow.workcell.model import TrackingConfig

STEP_S = 0.008


class SimArm:
    """A MotionBackend: constant-speed joint moves, constant-deceleration stops."""

    def __init__(self, clock: SimulatedClock, q: Sequence[float] = HOME) -> None:
        self.clock = clock
        self.q = np.array(q, dtype=float)
        self.direction = np.zeros(6)
        self.speed = 0.0
        self.goal: np.ndarray | None = None
        self.decel = 0.0
        self.action: str | None = None  # "move" | "stop" | None
        self.calls: list[tuple] = []
        clock.call_every(STEP_S, self.step)

    # MotionBackend
    def connect(self) -> None:
        self.calls.append(("connect",))

    def move_joints(self, q: Sequence[float], speed: float, acceleration: float) -> None:
        self.calls.append(("moveJ", tuple(q), speed, acceleration))
        self.goal = np.array(q, dtype=float)
        self.speed, self.action = speed, "move"

    def stop_joints(self, deceleration: float) -> None:
        self.calls.append(("stopJ", deceleration))
        self.decel, self.action = deceleration, "stop"

    def busy(self) -> bool:
        return self.action is not None

    def restore(self) -> None:
        pass

    def close(self) -> None:
        self.calls.append(("close",))

    # simulation
    def step(self) -> None:
        if self.action == "move" and self.goal is not None:
            delta = self.goal - self.q
            span = float(np.max(np.abs(delta)))
            if span <= self.speed * STEP_S:
                self.q, self.direction, self.action = self.goal.copy(), np.zeros(6), None
            else:
                self.direction = delta / span
                self.q = self.q + self.direction * self.speed * STEP_S
        elif self.action == "stop":
            self.speed = max(0.0, self.speed - self.decel * STEP_S)
            self.q = self.q + self.direction * self.speed * STEP_S
            if self.speed == 0.0:
                self.direction, self.action = np.zeros(6), None

    def qd(self) -> tuple[float, ...]:
        return tuple(self.direction * self.speed) if self.action else (0.0,) * 6

    def collide(self) -> None:
        """Something else stops the arm where it is (a protective stop)."""
        self.action, self.direction, self.speed = None, np.zeros(6), 0.0


class ArmReceiver:
    """The RTDE receive link of the simulated arm."""

    def __init__(self, arm: SimArm) -> None:
        self.arm = arm

    def open(self) -> None:
        pass

    def read(self) -> RtdeSample:
        return RtdeSample(self.arm.clock.now(), tuple(self.arm.q), self.arm.qd(), PLAYING)

    def tcp_position(self) -> tuple[float, float, float]:
        """A UR10's flange, as a controller with no tool offset reports it."""
        x, y, z = tcp_pose(self.arm.q)[:3]
        return (x, y, z)

    def restore(self) -> None:
        pass

    def close(self) -> None:
        pass


class SimDriveRobot(UrRobot):
    arm: SimArm

    def make_receiver(self):  # type: ignore[override]
        return ArmReceiver(self.arm)

    def make_motion(self):  # type: ignore[override]
        return self.arm


def drive_robot(clock: SimulatedClock, **options):
    cell = options.pop("cell", None) or workcell()
    robot, rec = make_robot({"host": "sim", "mode": "drive", **options}, cls=SimDriveRobot,
                            clock=clock, cell=cell)
    robot.arm = SimArm(clock)
    robot.open()
    robot.start()
    return robot, rec


def moves(arm: SimArm) -> list[tuple[float, ...]]:
    return [call[1] for call in arm.calls if call[0] == "moveJ"]


def test_a_motion_is_one_movej_per_waypoint_not_already_reached() -> None:
    clock = SimulatedClock()
    robot, rec = drive_robot(clock, speed=0.5, max_joint_speed_rad_s=2.0,
                             acceleration_rad_s2=1.2)
    robot.execute("tour", ["home", "qc1_in", "qc2_in"])
    assert robot.status().state == "moving" and robot.status().target == "qc1_in"
    assert robot.arm.calls[1] == ("moveJ", QC1_IN, 1.0, 1.2)  # home is where it stands
    assert run_until(clock, lambda: robot.status().state == "idle", 10.0)
    assert moves(robot.arm) == [QC1_IN, QC2_IN]
    assert robot.status().reason == "at qc2_in"
    targets = [s.target for s in rec.statuses if s.state == "moving"]
    assert targets == ["qc1_in", "qc2_in"]


def test_a_motion_already_complete_still_finishes_after_execute_returns() -> None:
    clock = SimulatedClock()
    robot, _ = drive_robot(clock)
    robot.execute("stay", ["home"])
    assert robot.status().state == "moving"  # never done inside execute()
    assert run_until(clock, lambda: robot.status().state == "idle", 0.5)
    assert moves(robot.arm) == []


def test_pause_is_a_stopj_and_resume_reissues_the_same_move() -> None:
    clock = SimulatedClock()
    robot, rec = drive_robot(clock, stop_deceleration_rad_s2=3.0)
    robot.execute("go", ["qc1_in"])
    run_until(clock, lambda: False, 0.2)
    robot.pause()
    assert robot.arm.calls[-1] == ("stopJ", 3.0)
    assert robot.status().state == "stopping"
    assert run_until(clock, lambda: robot.status().state == "paused", 2.0)
    stopped_at = robot.arm.q.copy()
    assert not np.allclose(stopped_at, QC1_IN)
    robot.resume()
    assert moves(robot.arm) == [QC1_IN, QC1_IN]
    assert run_until(clock, lambda: robot.status().state == "idle", 5.0)
    assert np.allclose(robot.arm.q, QC1_IN)
    assert rec.states()[:5] == ["idle", "moving", "stopping", "paused", "moving"]


def test_an_arm_stopped_by_something_else_is_paused_and_not_ours_to_resume() -> None:
    clock = SimulatedClock()
    robot, rec = drive_robot(clock)
    robot.execute("go", ["qc1_in"])
    run_until(clock, lambda: False, 0.2)
    robot.arm.collide()
    assert run_until(clock, lambda: robot.status().state == "paused", 0.5)
    assert "not by reachflow" in robot.status().reason
    assert any("stopped before reaching qc1_in" in w for w in rec.warnings())


class OneMotion(Task):
    type_name = "one-motion"

    def __init__(self) -> None:
        self.given = False

    def next_motion(self, now: float) -> MotionRequest | None:
        if self.given:
            return None
        self.given = True
        return MotionRequest("home_to_qc2", ("home", "qc2_in"))


def test_the_dispatcher_pauses_a_driven_robot_on_a_prediction_and_resumes_it_later() -> None:
    clock = SimulatedClock()
    # No hand data in this test: perception-loss holds are out of the way.
    cell = workcell(resume_after_s=0.5, tracking=TrackingConfig(hand_lost_s=1e6))
    robot, rec = drive_robot(clock, cell=cell)
    dispatcher = RobotSupervisor(cell, robot, OneMotion(), clock, rec.emit)
    dispatcher.start()
    assert run_until(clock, lambda: robot.status().target == "qc2_in", 0.5)
    run_until(clock, lambda: False, 0.2)
    dispatcher.observe(event_from_dict({"t": clock.now(), "type": "prediction", "origin": "N",
                        "target": "QC2_in", "scores": {"QC2_in": 0.95}}))
    assert robot.arm.calls[-1][0] == "stopJ"
    assert run_until(clock, lambda: robot.status().state == "paused", 2.0)
    paused = [e for e in rec.events if e["type"] == "robot" and e["state"] == "paused"]
    assert paused[-1]["reason"] == "predicted reach to QC2_in"
    withdrawn_at = clock.now()
    dispatcher.observe(event_from_dict({"t": clock.now(), "type": "prediction", "origin": "N",
                        "target": None, "scores": {}}))
    assert run_until(clock, lambda: robot.status().state == "moving", 1.0)
    assert clock.now() - withdrawn_at >= 0.5 - 1e-6  # the resume timer, not earlier
    assert run_until(clock, lambda: robot.status().state == "idle", 10.0)
    assert np.allclose(robot.arm.q, QC2_IN)
    assert dispatcher.figures()["stops"] == 1
