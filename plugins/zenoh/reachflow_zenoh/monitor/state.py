"""The monitor's picture of every workcell, built from the events on the network.

Pure and thread-safe: :meth:`MonitorState.ingest` takes a key and a payload (from the
Zenoh thread), :meth:`MonitorState.snapshot` gives the JSON-ready state (to the web
server's thread). A message that is not an event of the expected shape, or is larger
than :data:`MAX_EVENT_BYTES`, is counted (``malformed``, ``oversized``) and ignored:
nothing another machine sends can crash the monitor.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

MAX_EVENT_BYTES = 1024 * 1024
"""A summary with a long run's figures is a few kB; a megabyte is no event."""
TRACK_LENGTH = 60
"""Hand positions kept for the top view's track (2 s at 30 Hz)."""
MAX_WORKCELLS = 1000
"""A flood of made-up workcell names cannot grow the state without bound."""

Clock = Callable[[], float]


@dataclass
class Workcell:
    """One workcell's state, as its events tell it."""

    name: str
    robot: dict[str, Any] = field(default_factory=dict)
    prediction: dict[str, Any] = field(default_factory=dict)
    area: str | None = None
    summary: dict[str, Any] | None = None
    last_event_t: float | None = None
    stops: int = 0
    hold_reason: str | None = None
    events: int = 0
    track: deque[list[float]] = field(default_factory=lambda: deque(maxlen=TRACK_LENGTH))
    hand: list[float] | None = None
    areas: dict[str, Any] = field(default_factory=dict)
    seen: float = 0.0
    """Wall time (the state's clock) of the last message: what staleness counts from."""

    def as_dict(self, now: float, stale_s: float) -> dict[str, Any]:
        return {
            "robot": {**self.robot, "hold_reason": self.hold_reason, "stops": self.stops},
            "prediction": dict(self.prediction),
            "area": self.area,
            "summary": self.summary,
            "last_event_t": self.last_event_t,
            "stale": self.is_stale(now, stale_s),
            "events": self.events,
            "hand": self.hand,
            "track": list(self.track),
            "areas": self.areas,
        }

    def is_stale(self, now: float, stale_s: float) -> bool:
        """Silent for ``stale_s`` while its run had not ended."""
        return self.summary is None and now - self.seen > stale_s


class Malformed(ValueError):
    pass


class MonitorState:
    """Every workcell seen, and counts of what was refused."""

    def __init__(self, stale_s: float = 5.0, clock: Clock = time.monotonic) -> None:
        self.stale_s = stale_s
        self._clock = clock
        self._lock = threading.Lock()
        self._workcells: dict[str, Workcell] = {}
        self.malformed = 0
        self.oversized = 0
        self.accepted = 0

    # ------------------------------------------------------------------ input

    def ingest(self, key: str, payload: bytes) -> str | None:
        """One message; the workcell it changed, or None when it was refused."""
        if len(payload) > MAX_EVENT_BYTES:
            with self._lock:
                self.oversized += 1
            return None
        try:
            name, kind, event = _parse(key, payload)
        except Malformed:
            with self._lock:
                self.malformed += 1
            return None
        with self._lock:
            workcell = self._workcells.get(name)
            if workcell is None:
                if len(self._workcells) >= MAX_WORKCELLS:
                    self.malformed += 1
                    return None
                workcell = self._workcells[name] = Workcell(name)
            workcell.seen = self._clock()
            if kind == "areas":
                workcell.areas = event
            else:
                _apply(workcell, event)
            self.accepted += 1
        return name

    # ------------------------------------------------------------------ output

    def snapshot(self, names: set[str] | None = None) -> dict[str, Any]:
        """``{"workcells": {NAME: {...}}}`` (all, or only ``names``)."""
        now = self._clock()
        with self._lock:
            return {
                "workcells": {
                    name: wc.as_dict(now, self.stale_s)
                    for name, wc in sorted(self._workcells.items())
                    if names is None or name in names
                }
            }

    def stale_names(self) -> set[str]:
        now = self._clock()
        with self._lock:
            return {n for n, wc in self._workcells.items() if wc.is_stale(now, self.stale_s)}

    def counters(self) -> dict[str, int]:
        with self._lock:
            return {"accepted": self.accepted, "malformed": self.malformed,
                    "oversized": self.oversized, "workcells": len(self._workcells)}


def _parse(key: str, payload: bytes) -> tuple[str, str, dict[str, Any]]:
    """(workcell, ``event`` or ``areas``, the object) from a key and a payload."""
    chunks = key.split("/")
    if len(chunks) < 3 or not chunks[1]:
        raise Malformed(key)
    name = chunks[1]
    try:
        data = json.loads(payload)
    except (ValueError, UnicodeDecodeError):
        raise Malformed("not JSON") from None
    if not isinstance(data, dict):
        raise Malformed("not an object")
    if chunks[2] == "areas" and len(chunks) == 3:
        areas = data.get("areas")
        if not isinstance(areas, dict) or not all(_is_area(a) for a in areas.values()):
            raise Malformed("areas")
        return name, "areas", areas
    if len(chunks) != 4 or chunks[2] != "events":
        raise Malformed(key)
    if data.get("type") != chunks[3] or not _is_time(data.get("t")):
        raise Malformed("type or t")
    return name, "event", data


def _is_time(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _is_area(area: Any) -> bool:
    if not isinstance(area, dict):
        return False
    center = area.get("center")
    return (isinstance(center, list) and len(center) == 3 and all(map(_is_time, center))
            and _is_time(area.get("radius")))


def _position(value: Any) -> list[float] | None:
    """A hand position to the millimetre: the page draws no finer, and the state it is
    sent stays small."""
    if isinstance(value, list) and len(value) == 3 and all(map(_is_time, value)):
        return [round(float(v), 3) for v in value]
    return None


def _text(value: Any) -> str | None:
    return value if isinstance(value, str) else None


def _apply(wc: Workcell, event: dict[str, Any]) -> None:
    """What one event changes on a card. Unknown types only move ``last_event_t``."""
    kind = event["type"]
    if wc.summary is not None and kind != "summary":
        # the workcell's next run has begun: its card starts over
        wc.summary, wc.stops, wc.hold_reason = None, 0, None
        wc.robot, wc.prediction, wc.area = {}, {}, None
        wc.track.clear()
    wc.events += 1
    wc.last_event_t = float(event["t"])
    if kind == "hand":
        wc.hand = _position(event.get("position"))
        if wc.hand is not None:
            wc.track.append(wc.hand)
    elif kind == "area":
        wc.area = _text(event.get("area"))
    elif kind == "prediction":
        scores = event.get("scores")
        wc.prediction = {
            "origin": _text(event.get("origin")),
            "target": _text(event.get("target")),
            "scores": {k: v for k, v in scores.items() if _is_time(v)}
            if isinstance(scores, dict) else {},
            "eta_s": event.get("eta_s") if _is_time(event.get("eta_s")) else None,
        }
    elif kind == "robot":
        state = _text(event.get("state"))
        reason = _text(event.get("reason"))
        if state == "paused" and wc.robot.get("state") != "paused":
            wc.stops += 1
        if state in ("paused", "waiting") and reason:
            wc.hold_reason = reason
        wc.robot = {"state": state, "target": _text(event.get("target")),
                    "motion": _text(event.get("motion")), "reason": reason}
    elif kind == "summary":
        wc.summary = {k: v for k, v in event.items() if k not in ("type", "t")}
