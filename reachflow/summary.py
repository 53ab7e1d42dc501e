"""The run's ``summary``: figures counted from the event stream, and the figures of the
components that keep their own (judge, robot supervisor, robot backend, sensor).

The summary is the run's last event. It is built once, by the run graph's ``finish``,
whatever ended the run (the data, Ctrl-C, an error), so every event log ends with one.
"""

from __future__ import annotations

from typing import Any

from reachflow.event_records import (
    ContactEvent,
    EventRecord,
    HandEvent,
    MotionEvent,
    PredictionEvent,
)


class StreamCounts:
    """Counts what the summary reports from the event stream itself."""

    consumes = ("hand", "motion", "prediction", "contact")

    def __init__(self) -> None:
        self.samples = 0
        self.lost = 0
        self.reaches = 0
        self.learnt = 0
        self.predictions = 0
        self.contacts = 0
        self.min_distance_m: float | None = None
        self.first_t: float | None = None
        self.last_t: float | None = None

    def observe(self, event: EventRecord) -> None:
        match event:
            case HandEvent(t=t, position=position):
                self.samples += 1
                self.lost += position is None
                if self.first_t is None:
                    self.first_t = t
                self.last_t = t
            case MotionEvent(learnt=learnt):
                self.reaches += 1
                self.learnt += bool(learnt)
            case PredictionEvent(target=target) if target is not None:
                self.predictions += 1
            case ContactEvent(distance_m=distance):
                self.contacts += 1
                d = float(distance)
                self.min_distance_m = (
                    d if self.min_distance_m is None else min(self.min_distance_m, d)
                )

    def figures(self) -> dict[str, Any]:
        duration = (self.last_t - self.first_t) if self.first_t is not None else 0.0
        figures: dict[str, Any] = {
            "samples": self.samples,
            "lost_samples": self.lost,
            "duration_s": round(duration or 0.0, 3),
            "reaches": self.reaches,
            "learnt": self.learnt,
            "predictions": self.predictions,
        }
        if self.contacts:
            # Only backends that measure proximity (a simulator) emit contacts; a zero
            # from a run that cannot see them would read as "no contacts happened".
            figures["contacts"] = self.contacts
            figures["min_distance_m"] = self.min_distance_m
        return figures


def judged_figures(figures: dict[str, Any]) -> dict[str, Any]:
    """The judge's rates go into the summary; its per-reach records and its own reach
    count (the tracker's ``reaches`` is the one reported) stay out."""
    return {k: v for k, v in figures.items() if not isinstance(v, list) and k != "reaches"}
