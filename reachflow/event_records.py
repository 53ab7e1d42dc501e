"""Every event of a run as a typed record; the JSON Lines contract is ``as_dict()``.

The run's event bus builds one record per ``emit(type, **fields)``: a misspelt or
missing field is a ``TypeError`` at the line that emitted it, not a ``KeyError`` in some
subscriber later. The core's subscribers (summary counts, judge, hold policy, task)
receive records and match on their class; outputs and plugins receive ``as_dict()``,
the JSON-compatible dict the hook contract and the event log have always had.

``schemas/events.schema.json`` is the one description of the JSON form, written for
outside tools; ``tests/test_event_records.py`` checks that every record here has
exactly the fields that schema gives its type, so the two cannot drift apart. An event
type a plugin invents gets an :class:`OtherEvent`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar


@dataclass(frozen=True, slots=True, kw_only=True)
class EventRecord:
    """Common to every event: its time on the run's clock, and its ``type``."""

    TYPE: ClassVar[str] = ""
    t: float

    @property
    def type(self) -> str:
        return self.TYPE

    def as_dict(self) -> dict[str, Any]:
        """The event as the event log writes it: ``t``, ``type``, then the fields."""
        event: dict[str, Any] = {"t": self.t, "type": self.type}
        for name in _field_names(type(self)):
            event[name] = getattr(self, name)
        return event


_FIELD_NAMES: dict[type, tuple[str, ...]] = {}


def _field_names(cls: type) -> tuple[str, ...]:
    """A record class's fields but ``t``, in order; looked up once per class
    (``dataclasses.fields`` on every event was a measurable part of a replay)."""
    names = _FIELD_NAMES.get(cls)
    if names is None:
        names = tuple(f.name for f in fields(cls) if f.name != "t")
        _FIELD_NAMES[cls] = names
    return names


@dataclass(frozen=True, slots=True, kw_only=True)
class HandEvent(EventRecord):
    TYPE = "hand"
    position: list[float] | None
    confidence: float


@dataclass(frozen=True, slots=True, kw_only=True)
class AreaEvent(EventRecord):
    TYPE = "area"
    area: str | None
    left: str | None = None
    left_t: float | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class MotionEvent(EventRecord):
    TYPE = "motion"
    origin: str
    target: str
    learnt: bool


@dataclass(frozen=True, slots=True, kw_only=True)
class PredictionEvent(EventRecord):
    TYPE = "prediction"
    origin: str | None
    target: str | None
    scores: dict[str, float]
    eta_s: float | None = None
    """Estimated seconds until the hand enters ``target`` (None: unknown)."""
    probabilities: dict[str, float] = field(default_factory=dict)
    """Calibrated probability per scored area (empty: withdrawn, or an older log)."""
    etas: dict[str, float | None] = field(default_factory=dict)
    """Estimated seconds until the hand enters each area held at
    ``reactions.pause_probability`` (None: unknown); empty without that option."""


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotEvent(EventRecord):
    TYPE = "robot"
    state: str
    target: str | None
    reason: str
    motion: str | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class ContactEvent(EventRecord):
    TYPE = "contact"
    distance_m: float
    link: str


@dataclass(frozen=True, slots=True, kw_only=True)
class SpeedEvent(EventRecord):
    """The robot's speed scale changed (the distance guard slowing or restoring it)."""

    TYPE = "speed"
    scale: float
    reason: str


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorEvent(EventRecord):
    TYPE = "sensor"
    status: str
    message: str


@dataclass(frozen=True, slots=True, kw_only=True)
class WarningEvent(EventRecord):
    TYPE = "warning"
    message: str


@dataclass(frozen=True, slots=True, kw_only=True)
class SummaryEvent(EventRecord):
    """The run's figures; which ones depends on the components (see docs/events.md)."""

    TYPE = "summary"
    figures: dict[str, Any]

    def as_dict(self) -> dict[str, Any]:
        return {"t": self.t, "type": self.TYPE, **self.figures}


@dataclass(frozen=True, slots=True, kw_only=True)
class OtherEvent(EventRecord):
    """An event type reachflow itself does not define (a plugin's own)."""

    name: str
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def type(self) -> str:
        return self.name

    def as_dict(self) -> dict[str, Any]:
        return {"t": self.t, "type": self.name, **self.extra}


RECORDS: dict[str, type[EventRecord]] = {
    cls.TYPE: cls
    for cls in (
        HandEvent, AreaEvent, MotionEvent, PredictionEvent, RobotEvent,
        ContactEvent, SpeedEvent, SensorEvent, WarningEvent, SummaryEvent,
    )
}
"""The record class of each event type reachflow defines."""


def make_event(type: str, t: float, fields: Mapping[str, Any]) -> EventRecord:
    """The record of one emitted event; raises TypeError for a wrong set of fields."""
    if type == SummaryEvent.TYPE:
        return SummaryEvent(t=t, figures=dict(fields))
    cls = RECORDS.get(type)
    if cls is None:
        return OtherEvent(t=t, name=type, extra=dict(fields))
    return cls(t=t, **fields)


def event_from_dict(event: Mapping[str, Any]) -> EventRecord:
    """A record from the JSON form (a line of an event log)."""
    rest = {k: v for k, v in event.items() if k not in ("t", "type")}
    return make_event(str(event["type"]), float(event["t"]), rest)
