"""What the frames say: the run's state as the CAN output sees it, and when to announce it.

:class:`SignalState` follows the event stream (``robot``, ``prediction``, ``area``) and
turns it into the byte values of :mod:`reachflow_can.frames`. :func:`event_for` decides
which robot state changes deserve an event frame: every pause and every resume, plus the
other ways a robot can be held or released. Pure Python, no python-can.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from reachflow_can.frames import NO_CODE, STATE_CODES, UNKNOWN_STATE, EventKind, Flag

HOLD_STATES = frozenset({"stopping", "paused", "waiting", "lost"})
"""Robot states in which the robot is held (or may be: ``lost``)."""


def event_for(previous: str | None, new: str) -> EventKind | None:
    """The event frame a robot state change ``previous`` -> ``new`` sends, if any.

    ``previous`` is None before the first ``robot`` event. A change of reason or target
    alone (same state) sends nothing; the state frame still shows it. A state this
    version does not know announces a pause: a receiver must not assume the robot moves.
    """
    if new == previous:
        return None
    if new not in STATE_CODES:
        return EventKind.PAUSE
    if new == "stopping":
        return EventKind.PAUSE
    if new == "paused":
        return EventKind.STANDSTILL if previous == "stopping" else EventKind.PAUSE
    if new == "waiting":
        return EventKind.WAIT
    if new == "lost":
        return EventKind.LOST
    if previous in HOLD_STATES:
        return EventKind.RESUME if new == "moving" else EventKind.RELEASE
    return None


@dataclass(frozen=True)
class Codes:
    """Names to bytes: areas and joint states (0 is "none"), and the critical map."""

    areas: Mapping[str, int]
    joint_states: Mapping[str, int]
    critical_map: Mapping[str, str | None] = field(default_factory=dict)
    critical_areas: frozenset[str] = frozenset()

    def area(self, name: str | None) -> int:
        return NO_CODE if name is None else self.areas.get(name, NO_CODE)

    def joint_state(self, name: str | None) -> int:
        return NO_CODE if name is None else self.joint_states.get(name, NO_CODE)


@dataclass
class SignalState:
    """The run as the frames report it; :meth:`observe` keeps it current."""

    codes: Codes
    robot_state: str | None = None
    target: str | None = None
    """The joint state the robot is heading into."""
    predicted: str | None = None
    """The predictor's standing decision (area name), or None."""
    hand: str | None = None
    """The area the hand is in, or None."""
    running: bool = True
    acting: bool = True
    last_event: EventKind = EventKind.NONE
    event_counter: int = 0
    """Counts event frames' events (not copies), rolling 0-255; the first event is 1."""

    def observe(self, event: Mapping[str, object]) -> EventKind | None:
        """Take one event of the run; return the event frame it calls for, if any."""
        kind = event.get("type")
        if kind == "robot":
            new = str(event.get("state"))
            announce = event_for(self.robot_state, new)
            self.robot_state = new
            target = event.get("target")
            self.target = target if isinstance(target, str) else None
            return announce
        if kind == "prediction":
            target = event.get("target")
            self.predicted = target if isinstance(target, str) else None
        elif kind == "area":
            area = event.get("area")
            self.hand = area if isinstance(area, str) else None
        return None

    def count_event(self, kind: EventKind) -> int:
        """Record that an event frame announces ``kind``; return its event counter."""
        self.event_counter = (self.event_counter + 1) % 256
        self.last_event = kind
        return self.event_counter

    @property
    def target_area(self) -> str | None:
        return self.codes.critical_map.get(self.target) if self.target is not None else None

    def flags(self) -> int:
        flags = Flag(0)
        if self.running:
            flags |= Flag.RUNNING
        if self.acting:
            flags |= Flag.ACTING
        if self.predicted is not None and self.predicted == self.target_area:
            flags |= Flag.CONFLICT
        if self.robot_state is None or self.robot_state in HOLD_STATES or (
            self.robot_state not in STATE_CODES
        ):
            flags |= Flag.HELD
        if self.hand is not None and self.hand in self.codes.critical_areas:
            flags |= Flag.HAND_IN_CRITICAL
        return int(flags)

    def values(self) -> dict[str, int]:
        """Every field's byte except the per-frame ones (``counter``, ``copy``, ``checksum``)."""
        state = (
            UNKNOWN_STATE if self.robot_state is None
            else STATE_CODES.get(self.robot_state, UNKNOWN_STATE)
        )
        return {
            "state": state,
            "area": self.codes.area(self.predicted),
            "target": self.codes.joint_state(self.target),
            "target_area": self.codes.area(self.target_area),
            "hand": self.codes.area(self.hand),
            "flags": self.flags(),
            "event": int(self.last_event),
            "event_counter": self.event_counter,
        }
