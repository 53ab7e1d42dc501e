"""supervise mode against the fake controller process: Dashboard pause/play confirmed by
RTDE runtime_state, targets from the register or from the direction of travel."""

from __future__ import annotations

import time

import pytest
from ur_test_support import (
    HOME,
    QC1_IN,
    QC2_IN,
    SHUTTLE_REGISTER,
    commands_after,
    make_robot,
    opened,
    program,
    run_until,
    shuttle,
    start_fake,
    workcell,
)

from reachflow.clock import WallClock
from reachflow.components import ComponentError
from reachflow.event_records import event_from_dict
from reachflow.supervisor import RobotSupervisor
from reachflow.workcell.model import TrackingConfig

pytestmark = pytest.mark.xdist_group("ur-fake-controller")

REGISTER = SHUTTLE_REGISTER
SHUTTLE = shuttle()


def test_pause_and_play_are_confirmed_by_the_runtime_state(fake_controller) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME), "program": SHUTTLE})
    robot, rec = make_robot({"host": "127.0.0.1", "target_register": REGISTER})
    with opened(robot):
        clock = robot.context.clock
        assert (robot.status().state, robot.status().target) == ("moving", "qc1_in")
        before = time.monotonic_ns()
        robot.pause()
        assert robot.status().state == "stopping"  # shown at once, confirmed later
        assert fake.wait_for_command("pause", before, 2.0) is not None
        assert run_until(clock, lambda: robot.status().state == "paused", 2.0)
        assert robot.status().reason == "paused by reachflow"
        assert fake.steer("programState").startswith("PAUSED")
        robot.resume()
        assert fake.wait_for_command("play", before, 2.0) is not None
        run_until(clock, lambda: False, 0.1)
        assert robot.status().state == "moving"
        assert fake.steer("programState").startswith("PLAYING")
    assert rec.warnings() == []
    assert "stopping" in rec.states() and "paused" in rec.states()


def test_a_pendant_pause_is_reported_and_left_to_the_operator(fake_controller) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME), "program": SHUTTLE})
    robot, rec = make_robot({"host": "127.0.0.1", "target_register": REGISTER})
    with opened(robot):
        clock = robot.context.clock
        assert fake.steer("fake pendant pause") == "ok"
        assert run_until(clock, lambda: robot.status().state == "paused", 2.0)
        assert robot.status().reason == "paused on the pendant"
        before = time.monotonic_ns()
        robot.resume()
        run_until(clock, lambda: False, 0.2)
        assert commands_after(fake, before) == []
        assert robot.status().state == "paused"
    assert any("press play on the teach pendant" in w for w in rec.warnings())


def test_without_a_register_the_target_follows_the_direction_of_travel(fake_controller) -> None:
    tour = program([QC1_IN, HOME, QC2_IN, HOME], autoplay=True, speed_rad_s=2.0, dwell_s=0.1)
    start_fake(fake_controller, {"q": list(HOME), "program": tour})
    robot, rec = make_robot({"host": "127.0.0.1"})
    with opened(robot):
        run_until(robot.context.clock, lambda: False, 1.8)
    targets: list[str | None] = []
    for status in rec.statuses:
        if status.state == "moving" and (not targets or targets[-1] != status.target):
            targets.append(status.target)
    expected = iter(targets)
    assert all(t in expected for t in ["qc1_in", "home", "qc2_in", "home"]), targets
    assert None not in targets  # every leg was matched to a joint state


def test_a_prediction_pauses_the_pendant_program(fake_controller) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME), "program": SHUTTLE})
    cell = workcell(tracking=TrackingConfig(hand_lost_s=1e6))  # no hand data in this test
    clock = WallClock()
    robot, rec = make_robot({"host": "127.0.0.1", "target_register": REGISTER},
                            clock=clock, cell=cell)
    with opened(robot):
        dispatcher = RobotSupervisor(cell, robot, None, clock, rec.emit)
        dispatcher.start()
        assert robot.status().target == "qc1_in"
        before = time.monotonic_ns()
        dispatcher.observe(event_from_dict({"t": clock.now(), "type": "prediction", "origin": "N",
                            "target": "QC1_in", "scores": {"QC1_in": 0.97}}))
        arrived = fake.wait_for_command("pause", before, 2.0)
        assert arrived is not None
        assert run_until(clock, lambda: robot.status().state == "paused", 2.0)
        paused = [e for e in rec.events if e["type"] == "robot" and e["state"] == "paused"]
        assert paused[-1]["reason"] == "predicted reach to QC1_in"
        dispatcher.shutdown("test over")


def test_e_series_in_local_control_is_refused_with_what_to_switch(fake_controller) -> None:
    start_fake(fake_controller, {"version": [5, 11, 1, 108318], "remote_control": False})
    robot, _ = make_robot({"host": "127.0.0.1"})
    with pytest.raises(ComponentError) as info:
        robot.open()
    robot.close()
    message = str(info.value)
    assert "Local control" in message and "Remote Control" in message
    assert "\n" not in message


def test_remote_control_switched_off_during_the_run_makes_the_robot_lost(
    fake_controller,
) -> None:
    fake = start_fake(fake_controller, {"version": [5, 11, 1, 108318], "q": list(HOME),
                                        "program": SHUTTLE})
    robot, _ = make_robot({"host": "127.0.0.1", "target_register": REGISTER,
                           "reconnect_initial_s": 0.05, "reconnect_max_s": 0.1})
    with opened(robot):
        clock = robot.context.clock
        assert fake.steer("fake remote false") == "ok"
        robot.pause()
        assert run_until(clock, lambda: robot.status().state == "lost", 2.0)
        assert "Remote Control" in robot.status().reason
        run_until(clock, lambda: False, 0.3)
        assert robot.status().state == "lost"  # reconnecting fails while still in Local
        assert fake.steer("fake remote true") == "ok"
        assert run_until(clock, lambda: robot.status().state != "lost", 5.0)
        assert robot.status().state == "moving"  # fresh state: the pause never happened


def test_a_frequency_above_the_controllers_rate_is_refused_before_ur_rtde_waits_forever(
    fake_controller,
) -> None:
    start_fake(fake_controller, {"q": list(HOME)})  # a CB3: 125 Hz
    robot, _ = make_robot({"host": "127.0.0.1", "frequency": 500})
    started = time.monotonic()
    with pytest.raises(ComponentError, match="125 Hz on CB3"):
        robot.open()
    robot.close()
    assert time.monotonic() - started < 2.0
