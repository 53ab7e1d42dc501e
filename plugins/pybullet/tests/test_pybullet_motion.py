"""Pauses, resumes and reproducibility of the pybullet robot, from first principles.

At speed 1.0 with the UR10 defaults the base joint moves at 120 deg/s = 2.0944 rad/s and
decelerates at 300 deg/s^2 = 5.2360 rad/s^2: a pause from full speed takes v/a = 0.4 s
and travels v^2/2a = 0.41888 rad, which at the flange of a stretched-out arm (about 1.2 m
from the base axis) is about half a metre: not an instant stop.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pybullet_testing import pybullet_robot

STEP = 0.008
V0 = math.radians(120.0)
A0 = math.radians(300.0)
HOME = [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
FAR = [3.0, -1.571, 1.571, -1.571, -1.571, 0.0]  # only the base turns, by 3 rad


def test_a_pause_at_full_speed_decelerates_for_v_over_a() -> None:
    with pybullet_robot({"home": HOME, "far": FAR}) as (robot, clock, recorder):
        robot.execute("turn", ["far"])
        clock.advance_to(1.0)  # cruising: full speed was reached at 0.4 s
        assert robot.joint_velocities()[0] == pytest.approx(V0)
        at_pause = robot.joints()[0]
        flange_at_pause, _ = robot.flange_pose()
        robot.pause()
        clock.advance_to(1.2)
        assert robot.status().state == "stopping"
        assert robot.joints()[0] > at_pause + 0.1  # still travelling, not an instant stop
        clock.advance_to(3.0)
        stopped = recorder.first("paused")
        assert 1.0 + V0 / A0 <= stopped <= 1.0 + V0 / A0 + STEP + 1e-9
        assert robot.joints()[0] - at_pause == pytest.approx(V0 * V0 / (2 * A0), abs=1e-6)
        flange_stopped, _ = robot.flange_pose()
        # The flange of PyBullet's model really travelled: tens of centimetres.
        assert 0.2 < np.linalg.norm(flange_stopped - flange_at_pause) < 1.0


def test_resume_continues_to_the_same_target() -> None:
    with pybullet_robot({"home": HOME, "far": FAR}) as (robot, clock, recorder):
        robot.execute("turn", ["far"])
        clock.advance_to(1.0)
        robot.pause()
        clock.advance_to(2.0)
        paused_at = robot.joints()[0]
        robot.resume()
        assert robot.status().target == "far"
        clock.advance_to(6.0)
        arrived = recorder.first("idle", after=2.0)
        # From rest, 3 - paused_at rad left: accelerate 0.4 s, cruise, decelerate 0.4 s.
        left = 3.0 - paused_at
        expected = 2.0 + left / V0 + V0 / A0
        assert expected <= arrived <= expected + STEP + 1e-9
        assert np.allclose(robot.joints(), FAR)
        assert robot.status().reason == "at far"
        states = [status.state for _, status in recorder.statuses]
        assert states == ["idle", "moving", "stopping", "paused", "moving", "idle"]


def scripted_run() -> tuple[list, list]:
    """A move, a pause, a resume and a hand that the arm sweeps into."""
    with pybullet_robot({"home": HOME, "far": FAR}) as (robot, clock, recorder):
        robot.add_hand(0.04)
        robot.execute("turn", ["far"])
        clock.advance_to(0.2)
        # Put the hand where the wrist will be 0.6 rad further round the base axis.
        wrist, _ = robot.link_pose("wrist_2_link")
        c, s = math.cos(0.6), math.sin(0.6)
        robot.set_hand([c * wrist[0] - s * wrist[1], s * wrist[0] + c * wrist[1], wrist[2]])
        assert not recorder.events
        clock.advance_to(0.9)
        robot.pause()
        clock.advance_to(1.7)
        robot.resume()
        clock.advance_to(4.0)
        statuses = [(t, s.state, s.target, s.reason) for t, s in recorder.statuses]
        return recorder.events, statuses


def test_the_same_script_gives_identical_robot_events() -> None:
    first = scripted_run()
    second = scripted_run()
    assert first == second
    events, statuses = first
    assert len(statuses) == 6  # idle, moving, stopping, paused, moving, idle
    # The arm swept into the still hand: a contact found by a simulation step, not by
    # set_hand(), while the base was still short of 0.6 rad past where it was at 0.2 s.
    assert [e["type"] for e in events] == ["contact"]
    assert 0.2 < events[0]["t"] < 0.9


def test_time_figures_count_every_second_not_moving_as_idle() -> None:
    # One joint turns 1 rad at 120 deg/s and 300 deg/s^2: 0.4 s up to speed (0.419 rad),
    # 0.4 s down, (1 - 0.838) / 2.094 = 0.077 s cruising: 0.877 s moving in all.
    start = [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
    goal = [1.0, *start[1:]]
    with pybullet_robot({"a": start, "b": goal}) as (robot, clock, _recorder):
        clock.advance_to(1.0)
        assert robot.time_figures() == {"sim_s": 1.0, "robot_idle_s": 1.0}
        robot.execute("to_b", ["a", "b"])
        assert robot.destination == "b"
        clock.advance_to(4.0)
        figures = robot.time_figures()
        assert robot.destination is None  # idle again
    moving = 2 * math.radians(120) / math.radians(300) + (
        1.0 - math.radians(120) ** 2 / math.radians(300)
    ) / math.radians(120)
    assert moving == pytest.approx(0.877, abs=1e-3)
    assert figures["sim_s"] == 4.0
    # The robot notices it arrived at the next 8 ms step, so idle may be one step short.
    assert 4.0 - moving - 0.009 <= figures["robot_idle_s"] <= 4.0 - moving + 1e-3
