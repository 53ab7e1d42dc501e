"""The supervisor with the arm's geometry: a simulated UR10 that retreats, carries on
or pauses, measured on PyBullet's arm.

The layout is the default demo's (workcells/quality-control-sim.yaml): base at
[1.35, 0, 0.72], slot poses with the flange 3 cm above each slot area's centre.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest
from pybullet_testing import pybullet_robot
from reachflow_pybullet.robot import PyBulletRobot

from reachflow.api import URArm
from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, MotionRequest, Task
from reachflow.events import EventBus
from reachflow.geometry import Area
from reachflow.supervisor import RobotSupervisor
from reachflow.workcell.model import ComponentConfig, ReactionConfig, TrackingConfig, Workcell

BASE = (1.35, 0.0, 0.72)
JOINT_STATES = {
    "home": (-0.4225, -2.0967, 2.3337, -1.8078, -1.5708, 1.1483),
    "qc1_in": (0.4158, -1.2052, 2.2558, -2.6213, -1.5708, 1.9866),
    "qc2_in": (-0.9336, -1.2052, 2.2557, -2.6213, -1.5708, 0.6371),
}


@pytest.mark.parametrize("rpy", [(0.0, 0.0, 0.0), (0.0, 0.0, 90.0), (5.0, -10.0, 30.0)])
def test_the_core_arm_model_is_the_surface_pybullet_measures(rpy):
    # The conflict check plans with reachflow.arm_model; contacts are measured on the
    # PyBullet URDF. Both must be the same capsules wherever the base stands.
    arm = URArm(BASE, rpy)
    rng = np.random.default_rng(1)
    poses = {f"p{i}": tuple(rng.uniform(-math.pi, math.pi, 6)) for i in range(4)}
    for name, q in poses.items():
        with pybullet_robot({name: q}, base_position=BASE, base_rpy_deg=rpy) as (robot, _, _):
            measured = robot.arm_capsules()
            assert robot.surface_model().capsule_radius.tolist() == [c[2] for c in measured]
        planned = arm.capsules(q)
        for (s0, e0, r0), (s1, e1, r1) in zip(planned, measured, strict=True):
            assert np.allclose(s0, s1, atol=1e-6) and np.allclose(e0, e1, atol=1e-6)
            assert r0 == r1


class OneMotion(Task):
    type_name = "one-motion"

    def __init__(self, options, context, waypoints: Sequence[str]) -> None:
        super().__init__(options, context)
        self.waypoints = tuple(waypoints)
        self.asked = 0

    def next_motion(self, now: float) -> MotionRequest | None:
        self.asked += 1
        return MotionRequest("deliver", self.waypoints, "deliver") if self.asked == 1 else None


class Cell:
    """A PyBullet UR10, the supervisor with its geometry, and a bus, as the run wires them."""

    def __init__(
        self, waypoints: Sequence[str], start: str = "home", retreat: bool = True
    ) -> None:
        self.workcell = Workcell(
            path=None, name="conflicts", sensor=ComponentConfig("replay", {}, "sensor"),
            areas={
                "N": Area("N", (0.30, 0.0, 0.80), 0.08, 0.10),
                "QC1_in": Area("QC1_in", (0.85, -0.40, 0.80), 0.08, 0.10, critical=True),
                "QC2_in": Area("QC2_in", (0.85, 0.40, 0.80), 0.08, 0.10, critical=True),
            },
            tracking=TrackingConfig(hand_lost_s=0.5),
            robot=ComponentConfig("pybullet", {}, "robot"),
            joint_states=JOINT_STATES,
            critical_map={"qc1_in": "QC1_in", "qc2_in": "QC2_in"},
            resume_after_s=1.0,
            reactions=ReactionConfig(retreat=retreat),
        )
        self.clock = SimulatedClock()
        self.bus = EventBus(self.clock)
        self.events: list[dict] = []
        self.bus.subscribe(lambda record: self.events.append(record.as_dict()))
        context = ComponentContext(self.workcell, self.clock, self.bus.emit, "robot")
        self.robot = PyBulletRobot({"base_position": list(BASE), "start": start}, context)
        self.robot.open()
        self.robot.start()
        self.task = OneMotion({}, context, waypoints)
        self.supervisor = RobotSupervisor(
            self.workcell, self.robot, self.task, self.clock, self.bus.emit,
            geometry=self.robot,
        )
        self.bus.subscribe(self.supervisor.observe)
        self.supervisor.start()

    def until(self, t: float) -> None:
        while self.clock.now() < t - 1e-12:
            self.clock.advance_to(min(t, self.clock.now() + 0.05))
            self.bus.emit("hand", position=[0.3, 0.0, 0.8], confidence=1.0)

    def until_fraction(self, start: str, end: str, fraction: float) -> None:
        """Run until the arm is ``fraction`` of the way along ``start`` -> ``end``."""
        q0, q1 = np.array(JOINT_STATES[start]), np.array(JOINT_STATES[end])
        while True:
            done = np.max(np.abs(self.robot.joints() - q0)) / np.max(np.abs(q1 - q0))
            if done >= fraction:
                return
            self.until(self.clock.now() + 0.01)

    def predict(self, target: str | None) -> None:
        self.bus.emit("prediction", origin="N", target=target, scores={})

    def robot_events(self) -> list[dict]:
        return [e for e in self.events if e["type"] == "robot"]

    def close(self) -> None:
        self.supervisor.shutdown("test over")
        self.robot.stop()
        self.robot.close()


def test_an_arm_arriving_at_the_predicted_slot_retreats_then_finishes_the_job():
    cell = Cell(["home", "qc1_in"])
    try:
        cell.until_fraction("home", "qc1_in", 0.85)
        cell.predict("QC1_in")
        retreat = cell.robot_events()[-1]
        assert retreat["state"] == "moving" and retreat["target"] == "home"
        assert retreat["reason"].startswith("yield: predicted reach to QC1_in")
        cell.until(cell.clock.now() + 3.0)
        # Back at home and waiting while the reach stands (retreating never ends the job).
        waiting = cell.robot_events()[-1]
        assert waiting["state"] == "waiting" and waiting["target"] == "qc1_in"
        assert np.allclose(cell.robot.joints(), JOINT_STATES["home"], atol=1e-9)
        assert cell.task.asked == 1
        cell.predict(None)
        cell.until(cell.clock.now() + 6.0)
        assert np.allclose(cell.robot.joints(), JOINT_STATES["qc1_in"], atol=1e-9)
        figures = cell.supervisor.figures()
        assert figures["yields"] == 1 and figures["motions_completed"] == 1
        assert cell.task.asked >= 2  # asked again only once the job was done
        assert figures["held_unjustified_s"] > 0  # the hand never came to QC1_in
        assert figures["held_justified_s"] == 0
    finally:
        cell.close()


@pytest.mark.parametrize(
    ("fraction", "retreat"),
    [(0.85, False), (0.05, True)],
    ids=["arriving-without-retreat", "early-on-its-way"],
)
def test_an_arm_that_does_not_retreat_pauses_in_place(fraction: float, retreat: bool):
    # Without retreat even an arriving arm pauses; with it, one early on its way still
    # pauses, because it can stop clear of the slot.
    cell = Cell(["home", "qc1_in"], retreat=retreat)
    try:
        cell.until_fraction("home", "qc1_in", fraction)
        cell.predict("QC1_in")
        cell.until(cell.clock.now() + 1.0)
        assert cell.robot_events()[-1]["state"] == "paused"
        assert cell.supervisor.figures()["yields"] == 0
    finally:
        cell.close()


def test_an_arm_leaving_the_predicted_slot_carries_on():
    cell = Cell(["home"], start="qc1_in")
    try:
        cell.until_fraction("qc1_in", "home", 0.05)
        cell.predict("QC1_in")
        cell.until(cell.clock.now() + 0.2)
        assert cell.robot_events()[-1]["state"] == "moving"
        assert all(e["state"] not in ("paused", "stopping") for e in cell.robot_events())
    finally:
        cell.close()


def test_time_held_for_a_hand_that_came_is_justified():
    cell = Cell(["home", "qc1_in"])
    try:
        cell.until_fraction("home", "qc1_in", 0.05)
        cell.predict("QC1_in")
        cell.until(cell.clock.now() + 0.5)
        cell.bus.emit("area", area="QC1_in", left=None, left_t=None)
        cell.predict(None)
        cell.until(cell.clock.now() + 1.0)
        cell.bus.emit("area", area=None, left="QC1_in", left_t=cell.clock.now())
        cell.until(cell.clock.now() + 5.0)
        figures = cell.supervisor.figures()
        assert figures["held_justified_s"] > 1.5 and figures["held_unjustified_s"] == 0
    finally:
        cell.close()



