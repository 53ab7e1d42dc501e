"""What a timeline plot draws, as plain data: the events it keeps and the bands they make.

Nothing here imports matplotlib, so the meaning of the plot (which interval is drawn in
which row) is tested without drawing anything.

A run can last hours at 30 samples a second, so :class:`Timeline` keeps only the events
the plot shows (area, prediction, robot, contact, motion), as small tuples, and only the
first and last time of everything else (hand samples, warnings). Every track is a *step*
signal: an event sets a value that holds until the next event of the same track, which
is what :func:`step_bands` and :func:`robot_bands` turn into intervals.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

ROBOT_STATES = ("moving", "stopping", "paused", "waiting", "idle", "lost")
"""Every state a ``robot`` event may carry (schemas/events.schema.json), in legend order."""

PERCEPTION_PAUSED = "paused: hand data lost"
"""The robot track's label for a pause the perception-lost hold caused (the event's
``reason`` starts with ``perception lost``): drawn apart from a pause for a prediction,
because the two call for different things at the bench."""
HAND_LOST = "hand lost"
"""The hand track's label while the sensor delivers no hand position: not "in no area"."""


@dataclass(frozen=True)
class Band:
    """One interval of a track: ``label`` held from ``start`` to ``end`` (seconds).

    ``label`` is an area name (hand and prediction tracks), a robot state, or a joint
    state (the robot's target row). ``detail`` is the robot's target on state bands.
    """

    start: float
    end: float
    label: str
    detail: str | None = None

    @property
    def duration(self) -> float:
        return self.end - self.start


@dataclass(frozen=True)
class Contact:
    """A ``contact`` event: the hand came within the contact threshold of a robot link."""

    t: float
    distance_m: float
    link: str


@dataclass(frozen=True)
class Demonstration:
    """A ``motion`` event with ``learnt: true``: the reach that taught a motion class."""

    t: float
    origin: str
    target: str


@dataclass
class Timeline:
    """The events of one run that a timeline plot draws, kept compactly, in order."""

    areas: list[tuple[float, str | None]] = field(default_factory=list)
    """(t, area the hand entered, or None when it left every area)."""
    predictions: list[tuple[float, str | None]] = field(default_factory=list)
    """(t, predicted destination, or None when withdrawn)."""
    robot: list[tuple[float, str, str | None]] = field(default_factory=list)
    """(t, state, target joint state); an event repeating the last (state, target) with
    another reason is not kept: it changes nothing on the plot."""
    contacts: list[Contact] = field(default_factory=list)
    speeds: list[tuple[float, float]] = field(default_factory=list)
    """(t, speed scale) at each ``speed`` event (the distance guard slowing the robot)."""
    demonstrations: list[Demonstration] = field(default_factory=list)
    hand_lost: list[tuple[float, str | None]] = field(default_factory=list)
    """(t, HAND_LOST) where hand samples stop carrying a position, (t, None) where they
    carry one again: only the changes."""
    first_t: float | None = None
    """Time of the run's first event of any type (hand samples included)."""
    last_t: float | None = None
    summary: dict[str, Any] | None = None
    """The run's ``summary`` event, once it arrived."""

    @property
    def incomplete(self) -> bool:
        """The run did not end normally: no summary (yet), or one of a run an error
        stopped."""
        return stopped_by_error(self.summary)
    events: int = 0
    """Events seen, of every type."""

    def add(self, event: Mapping[str, Any]) -> None:
        """Keep what the plot needs from one event of the run."""
        t = float(event["t"])
        self.events += 1
        if self.first_t is None:
            self.first_t = t
        self.last_t = t if self.last_t is None else max(self.last_t, t)
        kind = event.get("type")
        if kind == "hand":
            lost = HAND_LOST if event.get("position") is None else None
            if (self.hand_lost[-1][1] if self.hand_lost else None) != lost:
                self.hand_lost.append((t, lost))
        elif kind == "area":
            self.areas.append((t, event.get("area")))
        elif kind == "prediction":
            self.predictions.append((t, event.get("target")))
        elif kind == "robot":
            state = str(event.get("state"))
            if state == "paused" and str(event.get("reason", "")).startswith("perception lost"):
                state = PERCEPTION_PAUSED
            change = (t, state, event.get("target"))
            if not self.robot or self.robot[-1][1:] != change[1:]:
                self.robot.append(change)
        elif kind == "contact":
            self.contacts.append(
                Contact(t, float(event.get("distance_m", 0.0)), str(event.get("link", "")))
            )
        elif kind == "speed":
            self.speeds.append((t, float(event.get("scale", 1.0))))
        elif kind == "motion" and event.get("learnt"):
            self.demonstrations.append(
                Demonstration(t, str(event.get("origin")), str(event.get("target")))
            )
        elif kind == "summary":
            self.summary = dict(event)

    def extend(self, events: Iterable[Mapping[str, Any]]) -> Timeline:
        for event in events:
            self.add(event)
        return self

    @property
    def end_t(self) -> float | None:
        """Where the tracks end: the summary's time, else the last event's."""
        if self.summary is not None:
            return float(self.summary["t"])
        return self.last_t


# --------------------------------------------------------------------------- bands


def step_bands(changes: Sequence[tuple[float, str | None]], end_t: float) -> list[Band]:
    """Intervals of a step signal: each change holds its value until the next change.

    ``None`` (the hand in no area, a withdrawn prediction) draws nothing. Consecutive
    changes to the same value make one band; empty bands (two changes at the same time)
    are dropped; the last value holds until ``end_t``, and changes after ``end_t`` are
    ignored. Changes are taken in time order (stable, so same-time changes keep the
    order they were published in: the later one wins).
    """
    return [Band(start, end, value) for start, end, value in _steps(changes, end_t)]


def robot_bands(
    changes: Sequence[tuple[float, str, str | None]], end_t: float
) -> tuple[list[Band], list[Band]]:
    """The robot track: (state bands, target bands).

    State bands are labelled with the state and carry the target as ``detail``; a new
    target in the same state starts a new band (``moving`` to q1, then ``moving`` to
    home). Target bands are labelled with the joint state the robot is heading into,
    whatever its state, and none is drawn while it has no target.
    """
    steps = _steps([(t, (state, target)) for t, state, target in changes], end_t)
    states = [Band(start, end, state, target) for start, end, (state, target) in steps]
    targets = step_bands([(t, target) for t, _, target in changes], end_t)
    return states, targets


def _steps(changes: Sequence[tuple[float, Any]], end_t: float) -> list[tuple[float, float, Any]]:
    """(start, end, value) of a step signal; see :func:`step_bands`."""
    ordered = sorted(changes, key=lambda change: change[0])
    steps: list[tuple[float, float, Any]] = []
    for i, (start, value) in enumerate(ordered):
        if value is None or start >= end_t:
            continue
        end = min(ordered[i + 1][0], end_t) if i + 1 < len(ordered) else end_t
        if end <= start:
            continue
        if steps and steps[-1][2] == value and steps[-1][1] == start:
            steps[-1] = (steps[-1][0], end, value)
        else:
            steps.append((start, end, value))
    return steps


def clip(bands: Iterable[Band], start: float, end: float) -> list[Band]:
    """The parts of ``bands`` inside [start, end] (for one panel of a long run)."""
    clipped = []
    for band in bands:
        lo, hi = max(band.start, start), min(band.end, end)
        if hi > lo:
            clipped.append(Band(lo, hi, band.label, band.detail))
    return clipped


def by_label(bands: Iterable[Band]) -> dict[str, list[Band]]:
    """Bands grouped by label (one row per area), in the order labels first appear."""
    grouped: dict[str, list[Band]] = {}
    for band in bands:
        grouped.setdefault(band.label, []).append(band)
    return grouped


def panel_windows(start: float, end: float, width_s: float | None) -> list[tuple[float, float]]:
    """Split [start, end] into panels of ``width_s`` seconds (one panel when None).

    Every panel spans a whole ``width_s``, also the last one, so one second has the same
    width on every panel of a page. A run of no duration still gets one panel.
    """
    if width_s is None or end - start <= width_s:
        return [(start, end if width_s is None else start + width_s)]
    count = math.ceil((end - start) / width_s - 1e-9)
    return [(start + i * width_s, start + (i + 1) * width_s) for i in range(count)]


def stopped_by_error(summary: Mapping[str, Any] | None) -> bool:
    return summary is None or summary.get("ended_by") == "error"


def summary_line(summary: Mapping[str, Any] | None, end_t: float | None = None) -> str:
    """The run's key figures in one line, for the plot's header.

    When an error stopped the run (its summary says ``ended_by: error``, or there is
    none) say so, so nobody reads a partial plot as a whole run.
    """
    if summary is None or stopped_by_error(summary):
        at = f" at t={end_t:.2f} s" if end_t is not None else ""
        why = f" ({summary['error']})" if summary is not None and summary.get("error") else ""
        return (
            f"INCOMPLETE: an error stopped the run{at}{why}; this shows its events up to then"
        )
    parts: list[str] = []
    critical = summary.get("critical_reaches")
    if isinstance(critical, int) and critical > 0:
        for key, label in (("in_time", "in time"), ("wrong", "wrong")):
            count = summary.get(key)
            if isinstance(count, int):
                parts.append(f"{label} {count}/{critical} ({100.0 * count / critical:.0f} %)")
    elif critical == 0:
        parts.append("no judged reach to a critical area")
    for key, label in (
        ("false_stops", "false stops"),
        ("stray_stops", "stray stops"),
        ("stops", "stops"),
    ):
        if isinstance(summary.get(key), int):
            parts.append(f"{label} {summary[key]}")
    if isinstance(summary.get("paused_s"), int | float):
        parts.append(f"paused {summary['paused_s']:.1f} s")
    if isinstance(summary.get("contacts"), int):
        parts.append(f"contacts {summary['contacts']}")
    if isinstance(summary.get("reaches"), int):
        parts.append(f"reaches {summary['reaches']}")
    if isinstance(summary.get("duration_s"), int | float):
        parts.append(f"{summary['duration_s']:.1f} s of data")
    if summary.get("ended_by"):
        parts.append(f"ended: {summary['ended_by']}")
    if summary.get("predict") is False:
        parts.append("--no-predict (predictions never paused the robot)")
    return "  ·  ".join(parts)
