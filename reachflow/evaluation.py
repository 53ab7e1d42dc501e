"""The judge: how good were the predictions of a run, from its event stream alone.

Implements DESIGN.md, "How predictions are judged". The judge needs only the ``hand``,
``area`` and ``prediction`` events, so it judges a live run, a replay, or an event log
read back from disk alike (:func:`judge_events`).

A reach A→B: A is the last area the hand entered, B the next *different* area it enters
(going back into A is not a reach). Its window is [t_leave, t_enter): t_leave is the
``left_t`` of the area event that last left A (the last sample inside A), t_enter the
time of the area event entering B (the first sample inside B). Within the window:

- B critical: *in time* when the last prediction names B; its *lead* is t_enter minus
  the time of the first prediction of that final unbroken run of B; *wrong* when any
  prediction names another critical area (a robot stopped for nothing). A reach can be
  in time and wrong at once (it named the wrong station first, then the right one).
- B neutral: one *false stop* for each distinct critical area predicted.
- The first reach of each motion class (A, B) is its demonstration: counted, not judged.

Beside the methods' figures, the judge gives the bound they are measured against (issue
#6): an *oracle* that knows each reach's target and names it as soon as the hand is
:data:`ORACLE_DISTANCE_M` from where it rested in A, on its last way out. Its lead, over
the judged critical reaches, is what the track leaves to any predictor that needs that
much motion to see where the hand goes.
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from reachflow.event_records import (
    AreaEvent,
    EventRecord,
    HandEvent,
    PredictionEvent,
    event_from_dict,
)
from reachflow.geometry import Area

VERDICT_DEMONSTRATION = "demonstration"
VERDICT_IN_TIME = "in_time"
VERDICT_LATE = "late"
"""A critical reach whose last prediction in the window did not name it (or none did)."""
VERDICT_OK = "ok"
"""A neutral reach during which no critical area was predicted."""
VERDICT_FALSE_STOP = "false_stop"
ORACLE_DISTANCE_M = 0.03
"""The oracle names the target once the hand is this far from its rest point: the
figure issue #6 gives for scale (a median lead of about 0.30 s on its real sets)."""
ORACLE_TRACK_S = 10.0
"""The oracle reads the hand's last 10 s (a stay and a reach, ``tracking.max_motion_s``
is 3 s by default): a judge's memory stays flat however long the hand is away."""


@dataclass
class ReachVerdict:
    """One reach as judged; ``lead_s`` only for in-time reaches."""

    origin: str
    target: str
    t_leave: float
    t_enter: float
    critical: bool
    verdict: str
    wrong: bool = False
    false_stops: int = 0
    lead_s: float | None = None
    stray_stops: int = 0
    """Critical areas other than the target named while the hand was still in the origin
    and withdrawn before it left: a robot stopped for nothing, outside every window."""
    predicted: list[str | None] = field(default_factory=list)
    """Targets of the prediction events in the window, in order (None: withdrawn)."""
    oracle_lead_s: float | None = None
    """A judged critical reach: t_enter minus when the hand was last
    ORACLE_DISTANCE_M from its rest point in the origin (None: no track, or the hand
    was never that far before it entered)."""

    @property
    def judged(self) -> bool:
        return self.verdict != VERDICT_DEMONSTRATION


class Judge:
    """Feed it every event in order with :meth:`observe`; read :meth:`figures` at the end.

    Event times are what count, not arrival order within a time step: a prediction at
    exactly t_enter is outside the window, one at exactly t_leave is inside.
    """

    def __init__(self, areas: Mapping[str, Area], pause_probability: float = 0.0) -> None:
        """``pause_probability`` > 0 judges what a robot with
        ``reactions.pause_probability`` holds: every area at that probability in a
        prediction counts as named, besides its target."""
        self._pause_p = pause_probability
        self._critical = {name for name, area in areas.items() if area.critical}
        self._here: str | None = None
        """The last area entered (A), or None before the first."""
        self._here_left_t: float | None = None
        """``left_t`` of the event that last left A."""
        self._here_since: float = 0.0
        """When A was entered (fallback start of the window, see :meth:`_window_start`)."""
        self._elsewhere_t: float | None = None
        """Time of the last area event that put the hand outside A."""
        self._predictions: list[tuple[float, str | None, frozenset[str]]] = []
        """(time, target, the areas it holds: the target, and with ``pause_probability``
        every area at it)."""
        self._scores: list[dict[str, float]] = []
        """The scores of each entry of ``_predictions`` (empty for a withdrawal)."""
        self._calibration: list[tuple[float, int]] = []
        """(probability, 1 if that area was the reach's target) for every area scored by
        every decision naming an area in a judged window."""
        self._seen_classes: set[tuple[str, str]] = set()
        self._areas = dict(areas)
        self._track: deque[tuple[float, tuple[float, float, float]]] = deque()
        """The hand's samples since it entered A (its stay there, then the reach)."""
        self._oracle_tracked = 0
        """Judged critical reaches with a track to judge the oracle on (none: an event
        log without hand events)."""
        self.reaches: list[ReachVerdict] = []

    # ------------------------------------------------------------------ input

    consumes = ("prediction", "area", "hand")
    """The events a judge reads: decisions, the areas the hand really entered, and the
    hand's track (for the oracle's bound)."""

    def observe(self, event: EventRecord) -> None:
        match event:
            case HandEvent(t=t, position=position) if position is not None:
                track = self._track
                track.append((float(t), (position[0], position[1], position[2])))
                while track[0][0] < t - ORACLE_TRACK_S:
                    track.popleft()
            case PredictionEvent(t=t, target=target, scores=scores, probabilities=probs):
                held = {target} if target is not None else set()
                if self._pause_p > 0.0:
                    held.update(a for a, p in probs.items() if p >= self._pause_p)
                self._predictions.append((float(t), target, frozenset(held)))
                self._scores.append(dict(scores) if target is not None else {})
            case AreaEvent():
                self._on_area(event)

    def _on_area(self, event: AreaEvent) -> None:
        t = float(event.t)
        left, area = event.left, event.area
        if left is not None and left == self._here and event.left_t is not None:
            self._here_left_t = float(event.left_t)
        if area == self._here:  # back in A: not a reach, and its decision is withdrawn
            self._elsewhere_t = None
            if self._predictions and self._predictions[-1][2]:
                self._predictions.append((t, None, frozenset()))
                self._scores.append({})
            return
        if self._here is not None and self._elsewhere_t is None:
            self._elsewhere_t = t
        if area is None:
            return
        if self._here is not None:
            self._judge_reach(self._here, area, self._window_start(t), t)
        while self._track and self._track[0][0] < t:  # the stay in B starts now
            self._track.popleft()
        self._here, self._here_since = area, t
        self._here_left_t = self._elsewhere_t = None
        # Predictions before this entry can belong to no later window.
        kept = [i for i, p in enumerate(self._predictions) if p[0] >= t]
        self._predictions = [self._predictions[i] for i in kept]
        self._scores = [self._scores[i] for i in kept]

    def _window_start(self, t_enter: float) -> float:
        """t_leave; if no event reported leaving A (a tracker that omits ``left_t``), the
        first event that put the hand elsewhere, else the time A was entered."""
        if self._here_left_t is not None:
            return self._here_left_t
        if self._elsewhere_t is not None:
            return self._elsewhere_t
        return self._here_since

    # ------------------------------------------------------------------ rules

    def _judge_reach(self, origin: str, target: str, t_leave: float, t_enter: float) -> None:
        before = [p for p in self._predictions if p[0] < t_leave]
        window = [p for p in self._predictions if t_leave <= p[0] < t_enter]
        scored = [
            s for p, s in zip(self._predictions, self._scores, strict=True)
            if t_leave <= p[0] < t_enter
        ]
        if before and before[-1][2]:
            # named before the hand left A and still standing: in force in the window
            window.insert(0, before.pop())
            scored.insert(0, self._scores[len(before)])
        stray = {a for _, _, held in before for a in held if a in self._critical and a != target}
        predicted = [target_ for _, target_, _ in window]
        holds = [held for _, _, held in window]
        critical = target in self._critical
        verdict = ReachVerdict(
            origin=origin,
            target=target,
            t_leave=t_leave,
            t_enter=t_enter,
            critical=critical,
            verdict=VERDICT_DEMONSTRATION,
            predicted=predicted,
            stray_stops=len(stray),
        )
        motion_class = (origin, target)
        if motion_class in self._seen_classes:
            for scores in scored:
                for area, p in scores.items():
                    self._calibration.append((float(p), int(area == target)))
        if motion_class not in self._seen_classes:
            self._seen_classes.add(motion_class)
        elif critical:
            others = self._critical - {target}
            verdict.wrong = any(held & others for held in holds)
            verdict.oracle_lead_s = self._oracle_lead(origin, t_leave, t_enter)
            if holds and target in holds[-1]:
                first = len(window) - 1
                while first > 0 and target in holds[first - 1]:
                    first -= 1
                verdict.verdict = VERDICT_IN_TIME
                verdict.lead_s = round(t_enter - window[first][0], 6)
            else:
                verdict.verdict = VERDICT_LATE
        else:
            named = {a for held in holds for a in held if a in self._critical}
            verdict.false_stops = len(named)
            verdict.verdict = VERDICT_FALSE_STOP if named else VERDICT_OK
        self.reaches.append(verdict)

    def _oracle_lead(self, origin: str, t_leave: float, t_enter: float) -> float | None:
        """t_enter minus the first sample ORACLE_DISTANCE_M from the hand's rest point in
        ``origin`` (the median of its samples there) after the last one nearer."""
        area = self._areas.get(origin)
        if area is None:
            return None
        stay = [p for t, p in self._track if t <= t_leave and area.contains(p)]
        if not stay:
            return None
        self._oracle_tracked += 1
        rest = tuple(statistics.median(p[d] for p in stay) for d in range(3))
        named: float | None = None
        for t, p in self._track:
            if t >= t_enter:
                break
            far = math.dist(p, rest) >= ORACLE_DISTANCE_M
            if not far:
                named = None
            elif named is None:
                named = t
        return round(t_enter - named, 6) if named is not None else None

    # ------------------------------------------------------------------ output

    def figures(self) -> dict[str, Any]:
        """The figures ``reachflow eval`` reports; JSON-compatible.

        ``reaches`` counts every reach seen, ``judged`` those that were not a
        demonstration, ``critical_reaches`` the judged reaches to critical areas (the
        denominator of ``in_time_rate`` and ``wrong_rate``, which are None without any).
        ``records`` holds one dict per reach, in order.
        """
        judged = [r for r in self.reaches if r.judged]
        critical = [r for r in judged if r.critical]
        in_time = [r for r in critical if r.verdict == VERDICT_IN_TIME]
        wrong = [r for r in critical if r.wrong]
        leads = [r.lead_s for r in in_time if r.lead_s is not None]
        oracle = [r.oracle_lead_s for r in critical if r.oracle_lead_s is not None]
        return {
            "reaches": len(self.reaches),
            "judged": len(judged),
            "critical_reaches": len(critical),
            "in_time": len(in_time),
            "wrong": len(wrong),
            "false_stops": sum(r.false_stops for r in judged),
            "stray_stops": sum(r.stray_stops for r in self.reaches),
            "in_time_rate": _rate(len(in_time), len(critical)),
            "wrong_rate": _rate(len(wrong), len(critical)),
            "median_lead_s": round(statistics.median(leads), 6) if leads else None,
            "lead_s": _percentiles(leads),
            "calibration": calibration_figures(self._calibration),
            "oracle": {
                "distance_m": ORACLE_DISTANCE_M,
                "in_time_rate": _rate(len(oracle), self._oracle_tracked),
                "median_lead_s": round(statistics.median(oracle), 6) if oracle else None,
                "lead_s": _percentiles(oracle),
            },
            "records": [_record(r) for r in self.reaches],
        }


def judge_events(areas: Mapping[str, Area], events: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """Judge a whole event stream (e.g. an event log read back) and return its figures."""
    judge = Judge(areas)
    for event in events:
        if event["type"] in Judge.consumes:
            judge.observe(event_from_dict(event))
    return judge.figures()


RELIABILITY_BINS = 10


def _percentiles(values: list[float]) -> dict[str, float | None]:
    """p10, p50, p90 of ``values`` (linear interpolation), None when empty."""
    if not values:
        return {"p10": None, "p50": None, "p90": None}
    ordered = sorted(values)

    def at(q: float) -> float:
        x = q * (len(ordered) - 1)
        i = int(x)
        j = min(i + 1, len(ordered) - 1)
        return round(ordered[i] + (x - i) * (ordered[j] - ordered[i]), 6)

    return {"p10": at(0.1), "p50": at(0.5), "p90": at(0.9)}


def calibration_figures(pairs: list[tuple[float, int]]) -> dict[str, Any]:
    """Brier score and reliability curve of (probability, outcome) pairs.

    The pairs are every area's score at every decision that named an area during a
    judged reach, the outcome 1 when that area was the reach's target: how far the
    probabilities a dispatcher would act on match how often they come true. Decisions
    are events (emitted when the decision changes), so a reach counts once per change.
    ``reliability`` has one entry per non-empty bin of width 1/RELIABILITY_BINS: the
    mean probability, the observed frequency and the count.
    """
    if not pairs:
        return {"pairs": 0, "brier": None, "reliability": []}
    brier = sum((p - y) ** 2 for p, y in pairs) / len(pairs)
    bins: dict[int, list[tuple[float, int]]] = {}
    for p, y in pairs:
        bins.setdefault(min(int(p * RELIABILITY_BINS), RELIABILITY_BINS - 1), []).append((p, y))
    curve = [
        {
            "p": round(sum(p for p, _ in members) / len(members), 4),
            "observed": round(sum(y for _, y in members) / len(members), 4),
            "count": len(members),
        }
        for _, members in sorted(bins.items())
    ]
    return {"pairs": len(pairs), "brier": round(brier, 6), "reliability": curve}


def _rate(count: int, total: int) -> float | None:
    return round(count / total, 6) if total else None


def _record(reach: ReachVerdict) -> dict[str, Any]:
    record = asdict(reach)
    record["lead"] = record.pop("lead_s")
    record["oracle_lead"] = record.pop("oracle_lead_s")
    return record
