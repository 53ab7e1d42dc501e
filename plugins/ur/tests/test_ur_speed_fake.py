"""Speed scaling in supervise mode against the fake controller: the slider over real RTDE."""

from __future__ import annotations

import math

import pytest
from test_ur_slow_fake import slider_values
from ur_test_support import HOME, make_robot, opened, run_until, shuttle, start_fake

from reachflow.components import ComponentError

pytestmark = pytest.mark.xdist_group("ur-fake-controller")


def joint_speed(robot) -> float:
    sample = robot._receiver.read()
    return math.sqrt(sum(v * v for v in sample.qd))


def test_a_scale_turns_the_slider_to_that_fraction_of_the_operators_and_back(
    fake_controller,
) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME), "program": shuttle()})
    assert fake.steer("fake slider 0.8") == "ok"  # the operator's setting
    robot, rec = make_robot({"host": "127.0.0.1", "target_register": 12})
    with opened(robot):
        clock = robot.context.clock
        assert run_until(clock, lambda: joint_speed(robot) > 0.39, 2.0)  # 0.5 rad/s × 0.8
        full = joint_speed(robot)
        robot.set_speed_scale(0.5)
        assert run_until(clock, lambda: slider_values(fake)[-1:] == [0.4], 2.0)
        # The controller ramps to the new speed (no jump), then runs at half of it.
        seen = []
        run_until(clock, lambda: seen.append(joint_speed(robot)) or False, 0.3)
        moving = [v for v in seen if v > 0]
        assert moving[-1] == pytest.approx(full / 2, rel=0.05)
        assert any(full / 2 * 1.05 < v < full * 0.95 for v in moving)  # on the way down
        assert robot.status().state == "moving"  # slowed, not paused
        assert fake.steer("programState").startswith("PLAYING")
        robot.set_speed_scale(1.0)
        assert run_until(clock, lambda: slider_values(fake)[-1:] == [0.8], 2.0)
    assert slider_values(fake) == [0.4, 0.8]
    assert [c for _, c in fake.commands() if c in ("pause", "play")] == []
    assert rec.warnings() == []


def test_without_a_scale_change_the_slider_is_left_alone(fake_controller) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME), "program": shuttle()})
    robot, _ = make_robot({"host": "127.0.0.1", "target_register": 12})
    with opened(robot):
        run_until(robot.context.clock, lambda: False, 0.2)
        assert not robot._slider.connected  # the IO link opens on the first change
    assert slider_values(fake) == []


def test_slow_mode_refuses_a_scale_it_cannot_honour(fake_controller) -> None:
    start_fake(fake_controller, {"q": list(HOME), "program": shuttle()})
    robot, _ = make_robot({"host": "127.0.0.1", "mode": "slow", "target_register": 12})
    with opened(robot), pytest.raises(ComponentError, match=r"supervise.*slider is the brake"):
        robot.set_speed_scale(0.5)
    with pytest.raises(ValueError, match="above 0"):
        robot.set_speed_scale(0.0)
