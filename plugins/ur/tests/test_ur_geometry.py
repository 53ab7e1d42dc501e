"""The ur-rtde robot as RobotGeometry: the arm's surface from the joints it streams, the
model named by ``arm:``, checked against the controller's TCP, and ``critical_map: auto``
for a real UR."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from reachflow_ur.geometry import ArmModelCheck, UrArmGeometry
from ur_test_support import make_robot, opened, start_fake

from reachflow.api import UR_MODELS, RobotGeometry, URArm
from reachflow.host import load_host
from reachflow.workcell import check_workcell

pytestmark = pytest.mark.xdist_group("ur-fake-controller")

POSE = [0.4, -1.3, 1.9, -2.2, -1.5708, 0.3]


@pytest.mark.parametrize(
    ("model", "tcp"),
    [
        # The zero pose of each arm as the robotics literature gives it (stretched along
        # -x, the tool offset sideways by d4 + d6, height d1 - d5).
        ("ur10", (-1.1843, -0.256141, 0.0116)),
        ("ur5", (-0.81725, -0.19145, -0.005491)),
    ],
)
def test_each_models_flange_at_zero_is_where_its_dh_table_puts_it(model, tcp) -> None:
    flange = URArm(dims=UR_MODELS[model]).flange([0.0] * 6)[:3, 3]
    assert flange == pytest.approx(tcp, abs=1e-6)


def test_a_pause_forecast_brakes_the_leading_axis_at_the_stop_deceleration() -> None:
    arm = UrArmGeometry("ur10", (0, 0, 0), (0, 0, 0), stop_deceleration_rad_s2=4.0)
    q, qd = np.array(POSE), np.array([1.0, -0.5, 0.0, 0.0, 0.2, 0.0])
    arm.observe(q, qd)
    stop = arm.stop_joints()
    # The leading axis covers v²/(2a) = 1/8 rad; the others stay on the path with it.
    assert stop[0] - q[0] == pytest.approx(1.0 / 8.0)
    assert (stop - q) == pytest.approx(qd * 0.125)
    arm.observe(q, np.zeros(6))
    assert arm.stop_joints() == pytest.approx(q)


def test_the_surface_follows_the_joints_the_controller_streams(fake_controller) -> None:
    fake = start_fake(fake_controller, {"q": POSE})
    robot, rec = make_robot({"host": "127.0.0.1", "base_position": [1.3, 0.0, 0.72],
                             "base_rpy_deg": [0, 0, 180]})
    assert RobotGeometry in type(robot).provides
    with opened(robot):
        time.sleep(0.05)
        robot.poll()
        assert robot.joints() == pytest.approx(POSE, abs=1e-9)
        # The flange capsule's end is the flange: the controller's TCP (no tool offset on
        # the fake), turned into the workcell by the base pose.
        *_, (_, end, _) = robot.arm_capsules()
        x, y, z = robot.tool_position()
        assert end == pytest.approx((1.3 - x, -y, 0.72 + z), abs=1e-6)
        assert fake.steer("fake q " + " ".join(map(str, [0.0] * 6))) == "ok"
        time.sleep(0.05)
        robot.poll()
        assert robot.joints() == pytest.approx([0.0] * 6, abs=1e-9)
    assert rec.warnings() == []


def steer(fake, q) -> None:
    assert fake.steer("fake q " + " ".join(map(str, q))) == "ok"
    time.sleep(0.05)  # a few RTDE packages later


@pytest.mark.parametrize(("model", "named"), [("ur10", None), ("ur5", "ur10"), ("ur10e", "ur10")])
def test_a_wrong_arm_model_is_named_once_the_arm_has_moved(fake_controller, model, named):
    fake = start_fake(fake_controller, {"q": POSE})  # the fake streams a UR10's kinematics
    robot, rec = make_robot({"host": "127.0.0.1", "arm": model})
    with opened(robot):
        for q in ([0.0] * 6, [-0.8, -2.0, 1.2, -1.0, 1.0, 0.0], POSE):
            steer(fake, q)
            robot.poll()
    if named is None:
        assert rec.warnings() == []
        return
    (warning,) = rec.warnings()  # once, however long it goes on
    assert f"`arm: {model}`" in warning and f"fit `arm: {named}` best" in warning


def test_the_model_check_reads_the_tcp_only_when_the_arm_has_moved() -> None:
    check = ArmModelCheck(UrArmGeometry("ur10", (0, 0, 0), (0, 0, 0), 4.0))
    assert check.due(POSE)
    check.observe(POSE, URArm().flange(POSE)[:3, 3])
    assert not check.due(np.array(POSE) + 0.29)
    assert check.due(np.array(POSE) + np.array([0, 0, 0.31, 0, 0, 0]))


CELL = """\
reachflow: 1
name: auto-map-ur
sensor: {{type: replay, positions: hand.csv}}
areas:
  QC1_in: {{center: [0.85, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}}
robot: {{type: {robot}, base_position: [1.35, 0.0, 0.72]{extra}}}
joint_states:
  home: [-0.4225, -2.0967, 2.3337, -1.8078, -1.5708, 1.1483]
  qc1_in: [0.4158, -1.2052, 2.2558, -2.6213, -1.5708, 1.9866]
critical_map: auto
"""


def derived_map(tmp_path: Path, robot: str, extra: str = "") -> dict:
    path = tmp_path / "cell.yaml"
    path.write_text(CELL.format(robot=robot, extra=extra))
    (tmp_path / "hand.csv").write_text("t,x,y,z\n0,0,0,0\n")
    result = check_workcell(path, load_host())
    assert result.ok, [str(d) for d in result.errors]
    return result.workcell.critical_map


def test_critical_map_auto_works_for_a_real_ur_as_for_the_simulated_one(tmp_path) -> None:
    simulated = derived_map(tmp_path, "pybullet")
    assert simulated == {"qc1_in": "QC1_in"}
    assert derived_map(tmp_path, "ur-rtde", ", host: 127.0.0.1") == simulated
    # A UR3 on the same joints is 0.7 m shorter: its tool stays far from the slot.
    assert derived_map(tmp_path, "ur-rtde", ", host: 127.0.0.1, arm: ur3") == {}


GUARDED = """\
reachflow: 1
name: guarded-ur
sensor: {{type: replay, positions: hand.csv}}
areas:
  QC1_in: {{center: [0.85, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}}
robot: {{type: ur-rtde, host: 127.0.0.1, mode: {mode}}}
task: {{type: {task}}}
joint_states:
  home: [-0.4225, -2.0967, 2.3337, -1.8078, -1.5708, 1.1483]
guard: distance
"""


@pytest.mark.parametrize(("mode", "task"), [("supervise", "pendant"), ("slow", "pendant"),
                                            ("drive", "cycle")])
def test_the_distance_guard_on_a_ur_needs_the_slider_free(tmp_path, mode, task) -> None:
    path = tmp_path / "cell.yaml"
    path.write_text(GUARDED.format(mode=mode, task=task))
    (tmp_path / "hand.csv").write_text("t,x,y,z\n0,0,0,0\n")
    errors = check_workcell(path, load_host()).errors
    if mode == "supervise":
        assert errors == []
        return
    (error,) = errors
    assert (error.line, error.key_path) == (10, "guard")
    assert f"mode {mode}" in error.message and "mode: supervise" in error.message
