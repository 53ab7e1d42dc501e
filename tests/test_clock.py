"""The run's clock: timers fire in time order at their own time, however time advances."""

from __future__ import annotations

import time

import pytest

from reachflow.clock import SimulatedClock, WallClock


def test_timers_fire_in_order_at_their_own_time_when_time_jumps():
    clock = SimulatedClock()
    fired: list[tuple[str, float]] = []
    clock.call_at(0.3, lambda: fired.append(("b", clock.now())))
    clock.call_at(0.1, lambda: fired.append(("a", clock.now())))
    clock.call_later(0.5, lambda: fired.append(("c", clock.now())))
    clock.advance_to(0.4)
    assert fired == [("a", 0.1), ("b", 0.3)]
    assert clock.now() == 0.4
    clock.advance_to(10.0)
    assert fired[-1] == ("c", 0.5)


def test_cancelled_timers_never_fire():
    clock = SimulatedClock()
    fired = []
    timer = clock.call_at(1.0, lambda: fired.append(1))
    timer.cancel()
    clock.advance_to(2.0)
    assert fired == []
    assert clock.next_deadline() is None


def test_a_periodic_timer_fires_once_per_period_until_cancelled():
    clock = SimulatedClock()
    ticks: list[float] = []
    timer = clock.call_every(0.25, lambda: ticks.append(clock.now()))
    clock.advance_to(1.0)
    assert ticks == [0.25, 0.5, 0.75, 1.0]
    timer.cancel()
    clock.advance_to(2.0)
    assert len(ticks) == 4


def test_a_timer_scheduled_by_a_timer_in_the_past_of_the_target_still_fires_on_the_way():
    clock = SimulatedClock()
    fired: list[float] = []

    def first() -> None:
        clock.call_later(0.2, lambda: fired.append(clock.now()))

    clock.call_at(0.1, first)
    clock.advance_to(1.0)
    assert fired == [pytest.approx(0.3)]


def test_time_never_goes_backwards():
    clock = SimulatedClock(start=5.0)
    clock.advance_to(3.0)
    assert clock.now() == 5.0


def test_the_same_schedule_gives_the_same_events_paced_or_not():
    def run(pace):
        clock = SimulatedClock(pace=pace)
        log: list[float] = []
        clock.call_every(0.01, lambda: log.append(round(clock.now(), 6)))
        for t in (0.013, 0.021, 0.05):
            clock.advance_to(t)
        return log

    start = time.monotonic()
    paced = run(1.0)
    elapsed = time.monotonic() - start
    assert run(None) == paced == [0.01, 0.02, 0.03, 0.04, 0.05]
    assert elapsed >= 0.045  # the paced clock waited for wall time


def test_period_must_be_positive():
    with pytest.raises(ValueError, match="period"):
        SimulatedClock().call_every(0.0, lambda: None)


def test_wall_clock_reads_monotonic_time_since_it_started():
    clock = WallClock()
    fired: list[float] = []
    clock.call_later(0.02, lambda: fired.append(clock.now()))
    clock.advance_to(0.03)
    assert fired and fired[0] >= 0.02
    assert clock.now() >= 0.03
