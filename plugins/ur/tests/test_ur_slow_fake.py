"""slow mode against the fake controller: the speed slider over RTDE, owned by one client."""

from __future__ import annotations

import socket
import struct

import pytest
from ur_test_support import HOME, make_robot, opened, run_until, shuttle, start_fake

from reachflow.components import ComponentError

pytestmark = pytest.mark.xdist_group("ur-fake-controller")

SHUTTLE = shuttle()


def slider_values(fake) -> list[float]:
    return [float(line.split()[-1]) for line in fake._lines if " speed_slider " in line]


def test_slow_turns_the_slider_down_and_back_to_the_operators_setting(fake_controller) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME), "program": SHUTTLE})
    assert fake.steer("fake slider 0.8") == "ok"  # the operator's setting
    robot, rec = make_robot({"host": "127.0.0.1", "mode": "slow", "target_register": 12,
                             "slow_fraction": 0.05})
    with opened(robot):
        clock = robot.context.clock
        robot.pause()
        assert run_until(clock, lambda: robot.status().state == "paused", 2.0)
        assert robot.status().reason == "slowed down by reachflow (speed slider)"
        assert fake.steer("programState").startswith("PLAYING")  # slowed, not paused
        robot.resume()
        assert run_until(clock, lambda: slider_values(fake)[-1:] == [0.8], 2.0)
        run_until(clock, lambda: False, 0.05)
        assert robot.status().state == "moving"
    assert slider_values(fake) == [0.05, 0.8]
    assert [c for _, c in fake.commands() if c in ("pause", "play")] == []
    assert rec.warnings() == []


def test_a_slider_owned_by_another_rtde_client_is_reported_as_such(fake_controller) -> None:
    start_fake(fake_controller, {"q": list(HOME), "program": SHUTTLE})
    other = socket.create_connection(("127.0.0.1", 30004), timeout=2.0)
    try:
        names = b"speed_slider_mask,speed_slider_fraction,"
        other.sendall(struct.pack(">HBH", 5, ord("V"), 2))
        other.sendall(struct.pack(">HB", 3 + len(names), ord("I")) + names)
        replies = b""
        while b"UINT32,DOUBLE" not in replies:  # the other client owns the slider now
            chunk = other.recv(64)
            assert chunk, "the fake hung up"
            replies += chunk
        robot, _ = make_robot({"host": "127.0.0.1", "mode": "slow"})
        with pytest.raises(ComponentError, match="controlled by another RTDE client"):
            robot.open()
        robot.close()
    finally:
        other.close()
