# reachflow_walkthrough/sensor.py
"""Sensor type ``walk-between``: a hand that walks the workcell's areas in a fixed order.

It needs no hardware and no file, so it is the smallest source that drives a whole run.
Every ``lose_every`` samples it loses the hand for ``lost_samples`` samples, as a real
sensor does, and yields those samples with no position rather than skipping them.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from typing import Any

from reachflow.api import (
    AreaEvent,
    ComponentContext,
    ComponentError,
    EventRecord,
    HandSample,
    Settings,
    SimulatedClock,
    Source,
    option,
)

LIFT_M = 0.12
"""How high the hand rises between two areas, so that it leaves the first one cleanly."""

Point = tuple[float, float, float]


class WalkBetween(Source):
    """Walks ``order`` ``laps`` times: dwell in an area, reach the next one, dwell, ..."""

    type_name = "walk-between"
    description = "A hand that walks the workcell's areas in a fixed order (example)."
    consumes = ("area",)  # observe() gets the tracker's area events, to count them
    emits = ("sensor",)

    class Settings(Settings):
        order: tuple[str, ...] | None = option(
            None, min_items=2, description="Areas to visit, in order; default all, in file order."
        )
        laps: int = option(3, minimum=1, description="How many times to walk the order.")
        rate_hz: float = option(30.0, exclusive_minimum=0, description="Samples per second.")
        reach_s: float = option(
            0.8, exclusive_minimum=0, description="Seconds from one area to the next."
        )
        dwell_s: float = option(0.6, minimum=0, description="Seconds the hand stays in an area.")
        lose_every: int = option(
            40, minimum=0, description="Every so many samples the hand is lost (0: never)."
        )
        lost_samples: int = option(
            3, minimum=1, description="How many samples in a row it is lost then."
        )

        def problems(self) -> Iterator[str]:
            if self.lose_every and self.lost_samples >= self.lose_every:
                yield (f"lost_samples: {self.lost_samples} must be less than lose_every "
                       f"({self.lose_every})")

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.stops: list[Point] = []
        self.delivered = 0
        self.lost = 0
        self.entries_seen = 0

    def make_clock(self) -> SimulatedClock:
        """Called before open(): the data is simulated, so the run is too (full speed)."""
        return SimulatedClock()

    def open(self) -> None:
        areas = self.context.workcell.areas
        order = self.settings.order or tuple(areas)
        unknown = [name for name in order if name not in areas]
        if unknown:
            raise ComponentError(
                f"order: no area {unknown[0]!r}; areas: {', '.join(areas)} (name those)"
            )
        self.stops = [areas[name].center for name in order] * self.settings.laps

    def samples(self) -> Iterator[HandSample]:
        """One sample every 1/rate_hz seconds from t = 0; returns when the walk is done."""
        s = self.settings
        leg_s = s.dwell_s + s.reach_s
        duration = leg_s * (len(self.stops) - 1) + s.dwell_s
        for i in range(int(duration * s.rate_hz) + 1):
            t = i / s.rate_hz
            if s.lose_every and i % s.lose_every >= s.lose_every - s.lost_samples:
                self.lost += 1
                yield HandSample(t, None, 0.0)  # lost: say so, never guess a position
            else:
                self.delivered += 1
                yield HandSample(t, self.position_at(t, leg_s))
        self.context.emit(
            "sensor",
            status="ended",
            message=f"walk-between: {len(self.stops)} visits done, {self.lost} samples lost",
        )

    def position_at(self, t: float, leg_s: float) -> Point:
        """Dwell at stop k, then a smooth, lifted reach to stop k + 1."""
        k = min(int(t // leg_s), len(self.stops) - 1)
        into = t - k * leg_s - self.settings.dwell_s
        here = self.stops[k]
        if k == len(self.stops) - 1 or into <= 0:
            return here
        there = self.stops[k + 1]
        u = 0.5 - 0.5 * math.cos(math.pi * min(into / self.settings.reach_s, 1.0))
        x, y, z = (a + u * (b - a) for a, b in zip(here, there, strict=True))
        return (x, y, z + LIFT_M * math.sin(math.pi * u))

    def observe(self, event: EventRecord) -> None:
        """Area events, typed; counted to report how many visits the tracker saw."""
        match event:
            case AreaEvent(area=area) if area is not None:
                self.entries_seen += 1

    def figures(self) -> dict[str, Any]:
        """Added to the run's summary; prefixed, so that no core figure is replaced."""
        return {
            "walk_samples": self.delivered + self.lost,
            "walk_lost": self.lost,
            "walk_visits": len(self.stops),
            "walk_visits_seen": self.entries_seen,
        }
