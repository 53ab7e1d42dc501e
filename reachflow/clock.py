"""The one clock that drives a run.

Everything time-based (the tracker's time-to-live and motion timeout, the dispatcher's
resume timer, robot simulation steps) schedules callbacks here instead of reading the
wall clock. A replay runs on a :class:`SimulatedClock` that jumps from sample to sample,
so it gives the same events as the same data in real time, only faster.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field

Callback = Callable[[], None]


@dataclass(order=True)
class Timer:
    """A scheduled callback; :meth:`cancel` stops it from ever running."""

    when: float
    seq: int
    callback: Callback = field(compare=False)
    period: float | None = field(default=None, compare=False)
    cancelled: bool = field(default=False, compare=False)

    def cancel(self) -> None:
        self.cancelled = True


class Clock:
    """Scheduler shared by both clocks. Subclasses say how time moves."""

    def __init__(self) -> None:
        self._now = 0.0
        self._queue: list[Timer] = []
        self._seq = itertools.count()

    def now(self) -> float:
        return self._now

    def call_at(self, when: float, callback: Callback) -> Timer:
        """Run ``callback`` once when the clock reaches ``when`` (seconds)."""
        timer = Timer(when, next(self._seq), callback)
        heapq.heappush(self._queue, timer)
        return timer

    def call_later(self, delay: float, callback: Callback) -> Timer:
        return self.call_at(self.now() + delay, callback)

    def call_every(self, period: float, callback: Callback, start: float | None = None) -> Timer:
        """Run ``callback`` every ``period`` seconds; cancel the returned timer to stop."""
        if period <= 0:
            raise ValueError("period must be positive")
        first = self.now() + period if start is None else start
        timer = Timer(first, next(self._seq), callback, period)
        heapq.heappush(self._queue, timer)
        return timer

    def next_deadline(self) -> float | None:
        self._drop_cancelled()
        return self._queue[0].when if self._queue else None

    def advance_to(self, when: float) -> None:
        """Move time forward to ``when``, running every callback due on the way, in order.

        While a callback runs, :meth:`now` is the time it was scheduled for, so a timer
        that fires between two samples sees its own time, not the next sample's.
        """
        while True:
            self._drop_cancelled()
            if not self._queue or self._queue[0].when > when:
                break
            timer = heapq.heappop(self._queue)
            self._wait_until(timer.when)
            self._now = max(self._now, timer.when)
            if timer.period is not None:
                timer.when += timer.period
                timer.seq = next(self._seq)
                heapq.heappush(self._queue, timer)
            timer.callback()
        self._wait_until(when)
        self._now = max(self._now, when)

    @property
    def waits_for_wall_time(self) -> bool:
        """True when time follows the wall clock (a live sensor, a paced replay): then
        data can arrive faster than it is processed, and the newest data matters most."""
        return False

    @property
    def simulated(self) -> bool:
        """True when time moves only as the run advances it (a replay, paced or not, or a
        closed-loop simulation): the run must then give the same events every time, so
        whatever runs beside the sample path (the learner) is waited for at defined
        points instead of by chance."""
        return True

    def _drop_cancelled(self) -> None:
        while self._queue and self._queue[0].cancelled:
            heapq.heappop(self._queue)

    def _wait_until(self, when: float) -> None:
        """Hook for clocks bound to wall time; a pure simulation never waits."""


class SimulatedClock(Clock):
    """Time moves only when the run advances it: as fast as the CPU allows.

    With ``pace=1.0`` it waits so that simulated time keeps up with wall time (a replay
    with ``realtime: true``); events are the same either way.
    """

    def __init__(self, start: float = 0.0, pace: float | None = None) -> None:
        super().__init__()
        self._now = start
        self._pace = pace
        self._wall_origin: float | None = None
        self._sim_origin = start

    @property
    def waits_for_wall_time(self) -> bool:
        return self._pace is not None

    def _wait_until(self, when: float) -> None:
        if self._pace is None:
            return
        if self._wall_origin is None:
            self._wall_origin = time.monotonic()
            self._sim_origin = self._now
        target = self._wall_origin + (when - self._sim_origin) / self._pace
        delay = target - time.monotonic()
        if delay > 0:
            time.sleep(delay)


class WallClock(Clock):
    """Seconds since the run started, read from the monotonic clock (live sensors)."""

    def __init__(self) -> None:
        super().__init__()
        self._origin = time.monotonic()

    @property
    def waits_for_wall_time(self) -> bool:
        return True

    @property
    def simulated(self) -> bool:
        return False

    def now(self) -> float:
        self._now = max(self._now, time.monotonic() - self._origin)
        return self._now

    def _wait_until(self, when: float) -> None:
        delay = when - (time.monotonic() - self._origin)
        if delay > 0:
            time.sleep(delay)
