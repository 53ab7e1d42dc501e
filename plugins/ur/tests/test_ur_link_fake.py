"""Link loss against the fake controller: killed (power cut) and frozen (hung controller,
pulled cable). The robot reports ``lost``, takes no commands, reconnects with backoff and
reports fresh state before anything resumes."""

from __future__ import annotations

import time

import pytest
from ur_test_support import (
    HOME,
    SHUTTLE_REGISTER,
    commands_after,
    make_robot,
    opened,
    run_until,
    shuttle,
    start_fake,
)

pytestmark = pytest.mark.xdist_group("ur-fake-controller")

REGISTER = SHUTTLE_REGISTER
SHUTTLE = shuttle()
OPTIONS = {"host": "127.0.0.1", "target_register": REGISTER, "link_timeout_s": 0.2,
           "reconnect_initial_s": 0.1, "reconnect_max_s": 0.4}


def test_a_killed_controller_is_lost_and_its_paused_program_resumes_only_on_fresh_state(
    fake_controller,
) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME), "program": SHUTTLE})
    robot, rec = make_robot(OPTIONS)
    with opened(robot):
        clock = robot.context.clock
        robot.pause()
        assert run_until(clock, lambda: robot.status().state == "paused", 2.0)
        fake.kill()
        lost_at = time.monotonic()
        assert run_until(clock, lambda: robot.status().state == "lost", 2.0)
        assert time.monotonic() - lost_at < 1.0  # link_timeout_s is 0.2 s
        assert robot.status().target == "qc1_in"  # the last target is kept for the log
        robot.resume()  # ignored: nothing is sent to a lost robot
        run_until(clock, lambda: False, 0.3)
        assert robot.status().state == "lost"

        # The controller comes back with the program still paused where it was.
        fake.config["program"] = {**SHUTTLE, "autoplay": False, "start_paused": True}
        fake.start()
        started = time.monotonic_ns()
        assert run_until(clock, lambda: robot.status().state != "lost", 10.0)
        assert (robot.status().state, robot.status().reason) == ("paused", "paused by reachflow")
        assert commands_after(fake, started) == ["PolyscopeVersion"]  # reconnect check only
        robot.resume()
        assert fake.wait_for_command("play", started, 2.0) is not None
        assert run_until(clock, lambda: robot.status().state == "moving", 1.0)
    lost = [s for s in rec.statuses if s.state == "lost"]
    assert len(lost) == 1 and "reconnecting" in lost[0].reason


def test_a_silent_controller_is_lost_although_its_socket_stays_open(fake_controller) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME), "program": SHUTTLE})
    robot, rec = make_robot(OPTIONS)
    with opened(robot):
        clock = robot.context.clock
        assert robot.status().state == "moving"
        interface = robot._receiver.interface  # type: ignore[union-attr]
        fake.freeze()
        try:
            assert run_until(clock, lambda: robot.status().state == "lost", 1.0)
            assert "no new RTDE data" in robot.status().reason
            assert interface.isConnected()  # why isConnected() is not the test
        finally:
            time.sleep(0.2)
            fake.thaw()
        # pause_on_link_loss: the Dashboard was still writable, so the program was paused,
        # and after the link is back the fresh state shows it paused, by reachflow.
        assert run_until(clock, lambda: robot.status().state != "lost", 10.0)
        assert run_until(clock, lambda: robot.status().state == "paused", 2.0)
        assert robot.status().reason == "paused by reachflow"
        assert "pause" in [line for _, line in fake.commands()]
        robot.resume()
        assert run_until(clock, lambda: robot.status().state == "moving", 2.0)
    assert rec.warnings() == []


def test_without_pause_on_link_loss_a_silent_controllers_program_plays_on(
    fake_controller,
) -> None:
    # The same silence as above, with pause_on_link_loss: false. The robot is still
    # reported lost and not commanded, but the program is not paused through the
    # Dashboard: once the link is back, fresh state shows it playing as it was.
    fake = start_fake(fake_controller, {"q": list(HOME), "program": SHUTTLE})
    robot, rec = make_robot({**OPTIONS, "pause_on_link_loss": False})
    with opened(robot):
        clock = robot.context.clock
        assert robot.status().state == "moving"
        fake.freeze()
        try:
            assert run_until(clock, lambda: robot.status().state == "lost", 1.0)
        finally:
            time.sleep(0.2)
            fake.thaw()
        assert run_until(clock, lambda: robot.status().state != "lost", 10.0)
        run_until(clock, lambda: False, 0.5)  # a paused program would show by now
        assert robot.status().state == "moving"
        assert robot.status().reason == "pendant program"
        assert "pause" not in [line for _, line in fake.commands()]
    assert "paused" not in rec.states()
