"""The fake controller's program behaves like a pendant program where the tests rely on it."""

from __future__ import annotations

import pytest
from reachflow_ur.fake.program import PAUSED, PAUSING, PLAYING, ProgramConfig, ProgramSim
from ur_test_support import HOME, QC1_IN


def run(sim: ProgramSim, seconds: float, dt: float = 0.002) -> None:
    for _ in range(round(seconds / dt)):
        sim.step(dt)


def test_the_register_is_written_before_each_move_and_the_move_takes_span_over_speed() -> None:
    sim = ProgramSim(HOME, ProgramConfig(waypoints=[list(QC1_IN), list(HOME)], targets=[1, 0],
                                         register=12, autoplay=True, speed_rad_s=1.0,
                                         dwell_s=0.1))
    assert sim.runtime_state == PLAYING and sim.registers[12] == 1
    # The largest joint change home -> qc1_in is 0.6 rad: 0.6 s at 1 rad/s.
    run(sim, 0.55)
    assert sim.q != list(QC1_IN) and max(abs(v) for v in sim.qd) == 1.0
    run(sim, 0.1)
    assert sim.q == list(QC1_IN) and sim.qd == [0.0] * 6
    run(sim, 0.1)  # dwell over: heading home, register says so
    assert sim.registers[12] == 0


def test_a_pause_decelerates_then_holds_and_play_continues_the_move() -> None:
    sim = ProgramSim(HOME, ProgramConfig(waypoints=[list(QC1_IN)], autoplay=True,
                                         speed_rad_s=1.0, pause_decel_s=0.1))
    run(sim, 0.2)
    assert sim.pause()
    run(sim, 0.05)
    assert sim.runtime_state == PAUSING and 0.0 < max(abs(v) for v in sim.qd) < 1.0
    run(sim, 0.06)
    assert sim.runtime_state == PAUSED and sim.qd == [0.0] * 6
    held = list(sim.q)
    run(sim, 0.2)
    assert sim.q == held
    assert sim.play()
    run(sim, 1.0)
    assert sim.q == list(QC1_IN)


def test_the_slider_scales_the_program_speed() -> None:
    sim = ProgramSim(HOME, ProgramConfig(waypoints=[list(QC1_IN)], autoplay=True,
                                         speed_rad_s=1.0))
    sim.slider = 0.25
    run(sim, 0.1)  # the controller ramps the speed towards the slider, 4 per second
    assert max(abs(v) for v in sim.qd) == pytest.approx(0.6, abs=0.02)
    run(sim, 0.2)
    assert max(abs(v) for v in sim.qd) == pytest.approx(0.25)
