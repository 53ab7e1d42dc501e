"""The PyBullet model's forward kinematics against the UR10's DH table, computed here.

The DH numbers are typed in again from Universal Robots' published table (not imported
from the plugin), so a wrong number in the model cannot agree with itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pybullet_testing import pybullet_robot

D = (0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922)
A = (0.0, -0.612, -0.5723, 0.0, 0.0, 0.0)
ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)

JOINT_VECTORS = {
    "zero": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    "home": [0.0, -1.571, 1.571, -1.571, -1.571, 0.0],
    "bench_q1": [-0.6, -1.1, 1.7, -2.1, -1.571, 0.0],
    "twisted": [2.5, -0.4, -2.2, 1.3, 0.7, -3.0],
    "folded": [-1.2, -2.6, 2.8, -0.2, 2.9, 1.1],
}


def dh_flange(q: list[float]) -> np.ndarray:
    """T = prod Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i): the flange in the base frame."""
    transform = np.eye(4)
    for theta, d, a, alpha in zip(q, D, A, ALPHA, strict=True):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        transform = transform @ np.array([
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ])
    return transform


def test_the_zero_pose_is_the_stretched_arm_the_dh_table_describes() -> None:
    # All joints at 0: the arm lies along -x: a2 + a3 = -1.1843 m, the wrist offsets
    # d4 along -y... worked out by hand: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
    expected = (-0.612 - 0.5723, -(0.163941 + 0.0922), 0.1273 - 0.1157)
    assert dh_flange(JOINT_VECTORS["zero"])[:3, 3] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("name", sorted(JOINT_VECTORS))
def test_flange_pose_matches_dh_forward_kinematics(name: str) -> None:
    q = JOINT_VECTORS[name]
    with pybullet_robot({name: q}) as (robot, _, _):
        position, rotation = robot.flange_pose()
    expected = dh_flange(q)
    assert np.linalg.norm(position - expected[:3, 3]) < 1e-3  # within 1 mm
    assert np.allclose(rotation, expected[:3, :3], atol=1e-6)


def test_the_base_pose_option_moves_the_whole_arm() -> None:
    q = JOINT_VECTORS["bench_q1"]
    with pybullet_robot({"q": q}, base_position=[1.0, 2.0, 0.5], base_rpy_deg=[0, 0, 90]) as (
        robot,
        _,
        _,
    ):
        position, _ = robot.flange_pose()
    x, y, z = dh_flange(q)[:3, 3]
    # A 90 degree yaw takes (x, y) to (-y, x), then the base offset is added.
    assert position == pytest.approx((1.0 - y, 2.0 + x, 0.5 + z), abs=1e-3)


def test_link_positions_follow_the_joints_as_the_robot_moves() -> None:
    start, goal = JOINT_VECTORS["home"], JOINT_VECTORS["bench_q1"]
    with pybullet_robot({"home": start, "q1": goal}) as (robot, clock, _):
        robot.execute("go", ["q1"])
        clock.advance_to(0.3)  # mid-move
        mid = robot.joints()
        assert not np.allclose(mid, start) and not np.allclose(mid, goal)
        assert np.linalg.norm(robot.link_positions()["tool0"] - dh_flange(list(mid))[:3, 3]) < 1e-3
        clock.advance_to(5.0)
        assert np.linalg.norm(robot.link_positions()["tool0"] - dh_flange(goal)[:3, 3]) < 1e-3
        assert set(robot.link_positions()) >= {"base_link", "forearm_link", "wrist_3_link"}


@pytest.mark.parametrize("name", ["home", "twisted"])
def test_the_geometry_service_gives_the_arm_where_the_kinematics_put_it(name: str) -> None:
    # RobotGeometry, as a viewer reads it: the last capsule (wrist 3) ends at the flange
    # the DH table gives, and every capsule shares an end with another (no loose piece).
    from reachflow.api import RobotGeometry

    q = JOINT_VECTORS[name]
    with pybullet_robot({name: q}) as (robot, _, _):
        assert isinstance(robot, RobotGeometry)
        capsules = robot.arm_capsules()
        assert robot.joints() == pytest.approx(q)
    assert np.linalg.norm(np.array(capsules[-1][1]) - dh_flange(q)[:3, 3]) < 1e-3
    assert len(capsules) == 8 and all(radius > 0 for _, _, radius in capsules)
    for i, (start, end, _) in enumerate(capsules):
        others = [np.array(p) for j, c in enumerate(capsules) if j != i for p in c[:2]]
        gap = min(np.linalg.norm(np.array(own) - o) for own in (start, end) for o in others)
        assert gap < 1e-6


def test_two_robots_in_one_process_keep_their_own_worlds() -> None:
    # Each robot has its own physics client: moving one never moves the other.
    first, second = JOINT_VECTORS["twisted"], JOINT_VECTORS["folded"]
    with pybullet_robot({"a": first}) as (one, _, _), pybullet_robot({"b": second}) as (
        two,
        _,
        _,
    ):
        assert np.linalg.norm(one.flange_pose()[0] - dh_flange(first)[:3, 3]) < 1e-3
        assert np.linalg.norm(two.flange_pose()[0] - dh_flange(second)[:3, 3]) < 1e-3
        assert one.client >= 0 and two.client >= 0 and one.client != two.client


def test_importing_the_plugin_does_not_import_pybullet() -> None:
    import subprocess
    import sys

    code = "import sys, reachflow_pybullet; print('pybullet' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"
