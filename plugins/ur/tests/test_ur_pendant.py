"""supervise / slow: brake bookkeeping confirmed by RTDE state; only our own pauses resume."""

from __future__ import annotations

import numpy as np
import pytest
from reachflow_ur.brakes import SliderBrake
from reachflow_ur.link import LinkLost
from reachflow_ur.pendant import PendantMode
from reachflow_ur.rtde_state import PAUSED, PAUSING, PLAYING, STOPPED, RtdeSample
from ur_test_support import HOME, JOINT_STATES, QC1_IN

from reachflow.components import ComponentError


class RecordingBrake:
    """A Dashboard-like brake: engaged when the program pauses."""

    name = "pause"
    done_text = "paused by reachflow"
    no_effect_hint = "check the pendant"

    def __init__(self, usable_after_loss: bool = True) -> None:
        self.sent: list[str] = []
        self.usable_after_loss = usable_after_loss

    def apply(self) -> None:
        self.sent.append("pause")

    def release(self) -> None:
        self.sent.append("play")

    def engaged(self, s: RtdeSample) -> bool:
        return s.runtime_state in (PAUSING, PAUSED)

    def released(self, s: RtdeSample) -> bool:
        return s.runtime_state == PLAYING

    def pause_on_link_loss(self) -> bool:
        return self.usable_after_loss


def playing(register: int | None = 1, state: int = PLAYING, safety: int = 1) -> RtdeSample:
    qd = tuple(0.3 * np.subtract(QC1_IN, HOME) / np.linalg.norm(np.subtract(QC1_IN, HOME)))
    moving = state == PLAYING
    return RtdeSample(1.0, HOME, qd if moving else (0.0,) * 6, state, safety_mode=safety,
                      register=register)


def mode(brake: RecordingBrake, warnings: list[str], register: int | None = 12) -> PendantMode:
    return PendantMode(brake, JOINT_STATES, warn=warnings.append, target_register=register,
                       command_timeout_s=1.0)


def test_a_pause_shows_stopping_until_runtime_state_confirms_it() -> None:
    brake, warnings = RecordingBrake(), []
    m = mode(brake, warnings)
    assert m.update(playing(), 0.0).state == "moving"
    assert m.status().target == "qc1_in"
    status = m.pause(0.1)
    assert (status.state, brake.sent) == ("stopping", ["pause"])
    assert m.update(playing(), 0.12).state == "stopping"  # not confirmed yet
    assert m.pause(0.13).state == "stopping" and brake.sent == ["pause"]  # not sent twice
    assert m.update(playing(state=PAUSING), 0.15).state == "stopping"
    paused = m.update(playing(state=PAUSED), 0.2)
    assert (paused.state, paused.reason) == ("paused", "paused by reachflow")
    assert m.resume(0.3).state == "moving" and brake.sent == ["pause", "play"]
    assert m.update(playing(), 0.35).state == "moving"
    assert warnings == []


def test_an_unconfirmed_pause_is_reported_and_the_real_state_shown_again() -> None:
    brake, warnings = RecordingBrake(), []
    m = mode(brake, warnings)
    m.update(playing(), 0.0)
    m.pause(0.0)
    assert m.update(playing(), 0.9).state == "stopping"
    assert m.update(playing(), 1.1).state == "moving"  # the dispatcher will ask again
    assert len(warnings) == 1 and "did not pause within 1 s" in warnings[0]
    m.pause(1.2)
    assert brake.sent == ["pause", "pause"]


def test_a_program_paused_on_the_pendant_is_not_resumed_by_reachflow() -> None:
    brake, warnings = RecordingBrake(), []
    m = mode(brake, warnings)
    m.update(playing(), 0.0)
    status = m.update(playing(state=PAUSED), 0.5)
    assert (status.state, status.reason) == ("paused", "paused on the pendant")
    assert m.resume(0.6).state == "paused"
    assert brake.sent == []
    assert "press play on the teach pendant" in warnings[0]


def test_no_resume_out_of_a_safety_stop() -> None:
    brake, warnings = RecordingBrake(), []
    m = mode(brake, warnings)
    m.update(playing(), 0.0)
    m.pause(0.1)
    status = m.update(playing(state=PAUSED, safety=3), 0.2)
    assert status.reason == "protective stop"
    m.resume(0.3)
    assert brake.sent == ["pause"]
    assert "protective stop" in warnings[0]


def test_a_stopped_program_is_idle_and_forgets_our_pause() -> None:
    brake, warnings = RecordingBrake(), []
    m = mode(brake, warnings)
    m.update(playing(), 0.0)
    m.pause(0.1)
    assert m.update(playing(state=STOPPED), 0.2).state == "idle"
    assert not m.paused_by_reachflow


def test_link_loss_pauses_a_playing_program_when_the_brake_still_works() -> None:
    brake, warnings = RecordingBrake(usable_after_loss=True), []
    m = mode(brake, warnings)
    m.update(playing(), 0.0)
    m.link_lost()
    assert brake.sent == ["pause"] and m.paused_by_reachflow

    other = RecordingBrake(usable_after_loss=False)
    m2 = mode(other, warnings)
    m2.update(playing(), 0.0)
    m2.link_lost()
    assert other.sent == []


def test_tasks_are_refused_in_pendant_modes() -> None:
    m = mode(RecordingBrake(), [])
    with pytest.raises(ComponentError, match="mode: drive"):
        m.execute("home_to_qc1", ["home", "qc1_in"], 0.0)


class StubIO:
    def __init__(self) -> None:
        self.values: list[float] = []
        self.ok = True

    def setSpeedSlider(self, fraction: float) -> bool:
        self.values.append(fraction)
        return self.ok

    def disconnect(self) -> None:
        pass


def slider(slow: float = 0.05, resume: float | None = None) -> tuple[SliderBrake, StubIO]:
    io = StubIO()
    brake = SliderBrake("127.0.0.1", slow_fraction=slow, resume_fraction=resume,
                        factory=lambda host: io)
    brake.connect()
    return brake, io


def test_slow_mode_turns_the_slider_down_and_back_to_where_the_operator_left_it() -> None:
    brake, io = slider()
    brake.check_state(RtdeSample(0.0, HOME, (0.0,) * 6, PLAYING, speed_fraction=0.8))
    brake.apply()
    brake.release()
    assert io.values == [0.05, 0.8]
    warnings: list[str] = []
    m = PendantMode(brake, JOINT_STATES, warn=warnings.append, target_register=None,
                    command_timeout_s=1.0)
    m.update(playing(None), 0.0)
    m.pause(0.1)
    slowed = RtdeSample(1.0, HOME, (0.01,) * 6, PLAYING, speed_fraction=0.05)
    status = m.update(slowed, 0.15)
    assert (status.state, status.reason) == ("paused", "slowed down by reachflow (speed slider)")


def test_the_slider_is_never_set_to_zero() -> None:
    brake, io = slider(slow=0.0, resume=0.5)
    brake.apply()
    assert io.values == [0.01]


def test_a_slider_already_down_at_start_is_refused() -> None:
    brake, _ = slider(slow=0.05)
    with pytest.raises(ComponentError, match="resume_fraction"):
        brake.check_state(RtdeSample(0.0, HOME, (0.0,) * 6, PLAYING, speed_fraction=0.05))


def test_a_slider_command_the_controller_refuses_is_a_lost_link() -> None:
    brake, io = slider(resume=0.5)
    io.ok = False
    with pytest.raises(LinkLost):
        brake.apply()


def test_a_slider_owned_by_another_client_is_named_as_such() -> None:
    def in_use(host: str):
        raise RuntimeError("One of the RTDE input registers are already in use! Currently ...")

    brake = SliderBrake("10.0.0.9", slow_fraction=0.05, resume_fraction=None, factory=in_use)
    with pytest.raises(ComponentError, match="controlled by another RTDE client"):
        brake.connect()
