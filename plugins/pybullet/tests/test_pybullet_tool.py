"""The pybullet robot's tool: the position it reports (ToolPosition) is in its own base
frame, at the TCP offset, wherever the base stands; the tool marker sits on it."""

from __future__ import annotations

import numpy as np
import pytest
from pybullet_testing import pybullet_robot

from reachflow.api import ToolPosition

pytest.importorskip("pybullet")

ZERO = (0.0,) * 6
UPRIGHT = (0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0)


def test_the_flange_is_where_the_ur10_dh_table_puts_it_whatever_the_base() -> None:
    # From the published DH table by hand: at zero the arm lies along -x, the flange at
    # (a2 + a3, -(d4 + d6), d1 - d5); upright it stands at d1 + |a2| + |a3| + d5.
    with pybullet_robot({"zero": ZERO, "up": UPRIGHT}, base_position=(0.4, -0.3, 0.7),
                        base_rpy_deg=(0.0, 5.0, 60.0)) as (robot, clock, _):
        assert isinstance(robot, ToolPosition)
        assert robot.tool_position() == pytest.approx((-1.1843, -0.256141, 0.0116), abs=1e-6)
        robot.execute("up", ["up"])
        clock.advance_to(clock.now() + 10.0)
        assert robot.tool_position() == pytest.approx((0.0, -0.256141, 1.4273), abs=1e-6)


def test_the_tcp_offset_and_the_tool_marker_follow_the_flange() -> None:
    with pybullet_robot({"zero": ZERO}, tcp_offset_m=(0.0, 0.0, 0.1),
                        tool_marker={"radius_m": 0.02}) as (robot, _, _):
        position, rotation = robot.flange_pose()
        assert robot.tcp_world() == pytest.approx(position + rotation @ [0.0, 0.0, 0.1])
        p = robot._p
        marker, _ = p.getBasePositionAndOrientation(robot._marker, physicsClientId=robot.client)
        assert marker == pytest.approx(robot.tcp_world(), abs=1e-6)
        robot.add_hand(0.04)
        robot.set_hand(robot.tcp_world())  # the hand inside the marker ball ...
        distance, link = robot.min_distance()
        # ... is measured against the arm alone: the flange's capsule ends 0.1 m away.
        assert link == "wrist_3_link" and distance == pytest.approx(0.1 - 0.045 - 0.04, abs=1e-3)
