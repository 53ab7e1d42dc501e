"""Hold time split by whether the operator really needed the area: the summary's
``held_justified_s``, ``held_unjustified_s`` and ``held_perception_s``.

Waiting for a person who holds the slot the robot needs is the point of the product;
waiting for a wrong or stray call is its cost. A hold on an area counts as *justified*
when the hand was in that area at some moment of the hold or within ``resume_after_s``
after it (it was there, or it got there); a "hand left" hold also when the hand was
there within ``resume_after_s`` before it began (the thesis' resume timer, guarding a
hand that has just gone). Otherwise it is *unjustified*: a wrong or stray call. Holds for missing
hand data are the sensor's, not the operator's, and are counted apart, as are holds of
the separation guard (``held_guard_s``), which keep the arm away from a hand anywhere.

Classifying needs the future (did the hand arrive after the hold?), so intervals are
kept and judged when the figures are asked for, at the end of the run.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Any

from reachflow.holds import Hold, HoldCause


@dataclass(frozen=True)
class _Interval:
    start: float
    end: float
    hold: Hold


class HoldLedger:
    """Collects the robot's hold intervals and the hand's area visits."""

    def __init__(self, resume_after_s: float) -> None:
        self._resume_after_s = resume_after_s
        self._intervals: list[_Interval] = []
        self._open: tuple[float, Hold] | None = None
        self._visits: dict[str, list[tuple[float, float]]] = {}
        self._hand: tuple[str, float] | None = None

    def holding(self, hold: Hold | None, now: float) -> None:
        """The robot is held by ``hold`` from now (None: it is not held)."""
        if self._open is not None:
            start, current = self._open
            if hold is not None and _same(hold, current):
                return
            if now > start:
                self._intervals.append(_Interval(start, now, current))
        self._open = (now, hold) if hold is not None else None

    def hand_in(self, area: str | None, now: float) -> None:
        """The hand entered ``area`` (None: left every area)."""
        if self._hand is not None:
            name, since = self._hand
            self._visits.setdefault(name, []).append((since, now))
        self._hand = (area, now) if area is not None else None

    def figures(self, now: float) -> dict[str, Any]:
        intervals = list(self._intervals)
        if self._open is not None and now > self._open[0]:
            intervals.append(_Interval(self._open[0], now, self._open[1]))
        visits = {k: sorted(v) for k, v in self._visits.items()}
        if self._hand is not None:
            visits.setdefault(self._hand[0], []).append((self._hand[1], now))
        split = {"held_justified_s": 0.0, "held_unjustified_s": 0.0,
                 "held_perception_s": 0.0, "held_guard_s": 0.0}
        for interval in intervals:
            split[self._kind(interval, visits)] += interval.end - interval.start
        return {k: round(v, 3) for k, v in split.items()}

    def _kind(self, interval: _Interval, visits: dict[str, list[tuple[float, float]]]) -> str:
        hold = interval.hold
        if hold.cause.is_perception:
            return "held_perception_s"
        if hold.area is None:
            return "held_guard_s"
        window_end = interval.end + self._resume_after_s
        window_start = interval.start
        if hold.cause is HoldCause.HAND_LEFT:  # the resume timer guards a hand just gone
            window_start -= self._resume_after_s
        spans = visits.get(hold.area, [])
        i = bisect.bisect_left(spans, (window_start,))
        candidates = spans[max(0, i - 1): i + 1]
        if any(start <= window_end and end >= window_start for start, end in candidates):
            return "held_justified_s"
        return "held_unjustified_s"


def _same(a: Hold, b: Hold) -> bool:
    """One hold continues while its area and kind stay (its text may change)."""
    return a.area == b.area and (a.cause.is_perception == b.cause.is_perception) and (
        (a.cause is HoldCause.PERCEPTION_LOST) == (b.cause is HoldCause.PERCEPTION_LOST)
    )
