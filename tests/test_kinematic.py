"""KinematicRobot: arrival times, decelerating pauses and limits, computed from first principles.

Numbers used below (speed 1.0, UR10 defaults): joint 0 may move at 120 deg/s = 2.0944 rad/s
and accelerate at 300 deg/s^2 = 5.2360 rad/s^2, so reaching full speed takes v/a = 0.4 s
over v^2/2a = 0.41888 rad.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from reachflow.builtins.kinematic import KinematicRobot
from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, ComponentError, RobotStatus
from reachflow.workcell.model import ComponentConfig, Workcell

STEP = 0.008
V0 = math.radians(120.0)  # joint 0 speed limit, rad/s
A0 = math.radians(300.0)  # joint 0 acceleration limit, rad/s^2


def make_robot(joint_states, **options):
    workcell = Workcell(
        path=None,
        name="kinematic-test",
        sensor=ComponentConfig("replay", {}, "sensor"),
        areas={},
        joint_states={k: tuple(v) for k, v in joint_states.items()},
    )
    clock = SimulatedClock()
    context = ComponentContext(workcell, clock, lambda type, **f: {"type": type, **f}, "robot")
    robot = KinematicRobot({"speed": 1.0, **options}, context)
    reports: list[tuple[float, RobotStatus]] = []
    robot.set_listener(lambda status: reports.append((clock.now(), status)))
    robot.open()
    robot.start()
    assert reports == [(0.0, RobotStatus("idle", reason=f"at {robot.settings.start or 'a'}"))]
    reports.clear()
    return robot, clock, reports


def single_joint(angle):
    return {"a": [0.0] * 6, "b": [angle, 0, 0, 0, 0, 0]}


def first_time(reports, state):
    return next(t for t, status in reports if status.state == state)


def test_full_speed_move_arrives_in_the_time_the_trapezoid_implies():
    robot, clock, reports = make_robot(single_joint(1.0))
    robot.execute("a_to_b", ["b"])
    # Accelerate 0.4 s, cruise the rest (1 - 2 * 0.41888 rad) at V0, decelerate 0.4 s.
    expected = 1.0 / V0 + V0 / A0  # 0.87746 s
    clock.advance_to(3.0)
    arrived = first_time(reports, "idle")
    assert expected <= arrived <= expected + STEP + 1e-9
    assert np.allclose(robot.joints(), [1.0, 0, 0, 0, 0, 0])
    assert robot.status() == RobotStatus("idle", reason="at b")


def test_short_move_never_reaches_full_speed():
    robot, clock, reports = make_robot(single_joint(0.5))
    robot.execute("a_to_b", ["b"])
    # 0.5 rad < 2 * 0.41888 rad: a triangle, peak sqrt(a*d), time 2*sqrt(d/a).
    expected = 2.0 * math.sqrt(0.5 / A0)  # 0.61804 s
    peak = 0.0
    while clock.now() < expected:
        clock.advance_to(clock.now() + STEP)
        peak = max(peak, abs(robot.joint_velocities()[0]))
    clock.advance_to(2.0)
    assert expected <= first_time(reports, "idle") <= expected + STEP + 1e-9
    assert peak == pytest.approx(math.sqrt(A0 * 0.5), rel=0.02)
    assert peak < V0


def test_speed_option_scales_the_joint_speed():
    robot, clock, reports = make_robot(single_joint(2.0), speed=0.5)
    robot.execute("a_to_b", ["b"])
    v = 0.5 * V0
    expected = 2.0 / v + v / A0  # accelerations are not scaled by speed
    clock.advance_to(10.0)
    assert expected <= first_time(reports, "idle") <= expected + STEP + 1e-9


def test_joints_are_synchronised_and_each_stays_within_its_limit():
    # Joint 2 (180 deg/s) must travel 2 rad, joint 0 (120 deg/s) 1 rad, joint 1 0.5 rad:
    # joint 2 sets the pace; every joint covers the same fraction of its way at all times.
    target = np.array([1.0, 0.5, 2.0, 0.0, 0.0, 0.0])
    robot, clock, reports = make_robot({"a": [0.0] * 6, "c": list(target)})
    limits = np.radians([120, 120, 180, 180, 180, 180])
    robot.execute("a_to_c", ["c"])
    peak = np.zeros(6)
    while robot.status().state == "moving":
        clock.advance_to(clock.now() + STEP)
        q, v = robot.joints(), robot.joint_velocities()
        fractions = q[:3] / target[:3]
        assert np.allclose(fractions, fractions[0])
        peak = np.maximum(peak, np.abs(v))
    assert np.all(peak <= limits + 1e-9)
    assert peak[2] == pytest.approx(limits[2])  # the pacing joint reaches its limit
    assert peak[0] == pytest.approx(limits[2] / 2)  # half the distance, half the speed
    vs, as_ = limits[2] / 2.0, A0 / 2.0  # path speed and acceleration limits per radian
    expected = 1.0 / vs + vs / as_  # 1.2366 s
    assert expected <= first_time(reports, "idle") <= expected + STEP + 1e-9


def test_pause_decelerates_over_v_over_a_and_travels_v2_over_2a():
    robot, clock, reports = make_robot(single_joint(2.0))
    robot.execute("a_to_b", ["b"])
    clock.advance_to(0.6)  # cruising since 0.4 s
    assert robot.joint_velocities()[0] == pytest.approx(V0)
    at_pause = robot.joints()[0]
    assert at_pause == pytest.approx(V0**2 / (2 * A0) + 0.2 * V0)
    robot.pause()
    assert robot.status().state == "stopping"
    clock.advance_to(0.8)  # half-way through the stop: still moving at half speed
    assert robot.status().state == "stopping"
    assert robot.joint_velocities()[0] == pytest.approx(V0 / 2)
    clock.advance_to(1.5)
    stop_time = V0 / A0  # 0.4 s
    paused_at = first_time(reports, "paused")
    assert 0.6 + stop_time <= paused_at <= 0.6 + stop_time + STEP + 1e-9
    assert robot.joints()[0] - at_pause == pytest.approx(V0**2 / (2 * A0))  # 0.41888 rad
    assert clock.next_deadline() is None  # no stepping while paused


def test_resume_reaches_the_same_target():
    robot, clock, reports = make_robot(single_joint(2.0))
    robot.execute("a_to_b", ["b"])
    clock.advance_to(0.6)
    robot.pause()
    clock.advance_to(1.5)
    stopped_at = robot.joints()[0]  # 0.83776 + 0.41888 = 1.25664 rad
    robot.resume()
    assert robot.status() == RobotStatus("moving", target="b", motion="a_to_b")
    remaining = 2.0 - stopped_at  # 0.74336 rad: too short for full speed
    expected = 1.5 + 2.0 * math.sqrt(remaining / A0)
    clock.advance_to(5.0)
    assert expected <= first_time(reports, "idle") <= expected + STEP + 1e-9
    assert np.allclose(robot.joints(), [2.0, 0, 0, 0, 0, 0])


def test_resume_while_still_stopping_accelerates_again():
    robot, clock, _ = make_robot(single_joint(2.0))
    robot.execute("a_to_b", ["b"])
    clock.advance_to(0.6)
    robot.pause()
    clock.advance_to(0.7)
    slowed = robot.joint_velocities()[0]
    assert slowed == pytest.approx(V0 - 0.1 * A0)
    robot.resume()
    clock.advance_to(0.75)
    assert robot.joint_velocities()[0] == pytest.approx(slowed + 0.05 * A0)
    clock.advance_to(5.0)
    assert robot.status().state == "idle"
    assert np.allclose(robot.joints(), [2.0, 0, 0, 0, 0, 0])


def test_waypoints_are_reported_in_order_and_each_segment_stops():
    robot, clock, reports = make_robot(single_joint(1.0))
    robot.execute("out_and_back", ["b", "a"])
    clock.advance_to(5.0)
    segment = 1.0 / V0 + V0 / A0
    targets = [(t, s.target) for t, s in reports if s.state == "moving"]
    assert [name for _, name in targets] == ["b", "a"]
    assert segment <= targets[1][0] <= segment + STEP + 1e-9
    # The second segment starts when the first ended, so steps do not add up.
    assert 2 * segment <= first_time(reports, "idle") <= 2 * segment + STEP + 1e-9


def test_no_steps_while_idle_and_a_motion_to_where_it_stands_ends_on_the_next_step():
    robot, clock, reports = make_robot(single_joint(1.0))
    assert clock.next_deadline() is None
    robot.execute("stay", ["a"])
    assert robot.status().state == "moving"  # never finishes inside execute()
    clock.advance_to(STEP)
    assert reports[-1] == (STEP, RobotStatus("idle", reason="at a"))
    assert clock.next_deadline() is None


def test_starting_joint_state_and_unknown_names_are_reported_with_advice():
    robot, _, _ = make_robot(single_joint(1.0), start="b")
    assert np.allclose(robot.joints(), [1.0, 0, 0, 0, 0, 0])
    with pytest.raises(ComponentError, match=r"start: unknown joint state 'bb'; did you mean 'b'"):
        make_robot(single_joint(1.0), start="bb")
    with pytest.raises(ComponentError, match=r"waypoint 1: unknown joint state 'c'.*valid: a, b"):
        robot.execute("m", ["a", "c"])


# ---------------------------------------------------------------- speed scale


def sampled(robot, clock, until, step=0.002):
    """(t, q0, v0) every ``step`` up to ``until``: the motion as a 500-Hz trace."""
    trace = []
    while clock.now() < until - 1e-12:
        clock.advance_to(min(until, clock.now() + step))
        trace.append((clock.now(), robot.joints()[0], robot.joint_velocities()[0]))
    return trace


def max_accel(trace):
    return max(abs(b[2] - a[2]) / (b[0] - a[0]) for a, b in itertools.pairwise(trace))


def test_lowering_the_scale_mid_motion_decelerates_to_the_new_speed_at_the_limit():
    robot, clock, _ = make_robot(single_joint(2.0))
    robot.execute("a_to_b", ["b"])
    clock.advance_to(0.5)  # cruising at V0
    q_before = robot.joints()[0]
    robot.set_speed_scale(0.5)
    assert robot.joints()[0] == q_before  # no jump in position
    assert robot.joint_velocities()[0] == pytest.approx(V0)  # nor in speed
    clock.advance_to(0.5 + 0.25 * V0 / A0)  # half-way through the slow-down
    assert robot.joint_velocities()[0] == pytest.approx(0.75 * V0)
    trace = sampled(robot, clock, 0.5 + 0.5 * V0 / A0 + 0.05)
    assert trace[-1][2] == pytest.approx(V0 / 2)  # at the new peak after (V0/2)/A0
    assert max_accel(trace) <= A0 * 1.001
    clock.advance_to(5.0)
    assert robot.status().state == "idle"
    assert np.allclose(robot.joints(), [2.0, 0, 0, 0, 0, 0])


def test_a_scaled_motion_takes_longer_and_raising_the_scale_accelerates_smoothly():
    plain, clock, reports = make_robot(single_joint(2.0))
    plain.execute("a_to_b", ["b"])
    clock.advance_to(5.0)
    full_time = first_time(reports, "idle")

    robot, clock, reports = make_robot(single_joint(2.0))
    robot.set_speed_scale(0.25)
    robot.execute("a_to_b", ["b"])
    clock.advance_to(0.6)
    assert robot.joint_velocities()[0] == pytest.approx(0.25 * V0)  # the peak is scaled
    trace = sampled(robot, clock, 0.6)
    robot.set_speed_scale(1.0)
    trace = sampled(robot, clock, 0.9)
    assert trace[-1][2] == pytest.approx(min(V0, 0.25 * V0 + 0.3 * A0))
    assert max_accel(trace) <= A0 * 1.001
    clock.advance_to(10.0)
    scaled_time = first_time(reports, "idle")
    assert scaled_time > full_time + 0.3
    assert np.allclose(robot.joints(), [2.0, 0, 0, 0, 0, 0])


def test_scale_persists_across_motions_and_pause_resume_keeps_it():
    robot, clock, _ = make_robot(single_joint(2.0))
    robot.set_speed_scale(0.5)
    robot.execute("a_to_b", ["b"])
    clock.advance_to(1.0)
    assert robot.joint_velocities()[0] == pytest.approx(0.5 * V0)
    robot.pause()
    clock.advance_to(1.0 + 0.5 * V0 / A0 + 0.02)  # a half-speed stop takes half the time
    assert robot.status().state == "paused"
    robot.resume()
    clock.advance_to(1.5)
    assert robot.joint_velocities()[0] == pytest.approx(0.5 * V0)  # resumed at the scale
    clock.advance_to(10.0)
    assert robot.status().state == "idle"
    robot.execute("b_to_a", ["a"])
    clock.advance_to(10.5)
    assert robot.joint_velocities()[0] == pytest.approx(-0.5 * V0)  # next motion too
    assert robot.speed_scale == 0.5


def test_lowering_the_scale_while_braking_onto_a_waypoint_still_arrives_there():
    robot, clock, _ = make_robot(single_joint(1.0))
    robot.execute("a_to_b", ["b"])
    clock.advance_to(0.7)  # decelerating since 1/V0 - 0.4 + 0.4 ≈ 0.477 s
    robot.set_speed_scale(0.1)
    trace = sampled(robot, clock, 2.0)
    assert robot.status().state == "idle"
    assert np.allclose(robot.joints(), [1.0, 0, 0, 0, 0, 0])
    assert max_accel(trace) < 1.2 * A0


@pytest.mark.parametrize("scale", [0.0, -0.5, 1.5, float("nan")])
def test_a_scale_outside_0_to_1_is_refused(scale):
    robot, _, _ = make_robot(single_joint(1.0))
    with pytest.raises(ValueError, match="above 0 and at most 1"):
        robot.set_speed_scale(scale)
