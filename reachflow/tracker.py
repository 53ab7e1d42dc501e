"""The trajectory manager (thesis 4.3.2): where the hand is, and which reach it is in.

The tracker keeps recent hand positions for a time-to-live, knows the area the hand is
in and the one it came from, segments motions between areas with a motion timeout, and
decides when the motion library learns (a completed motion) and when it predicts (the
hand is between areas and has moved at least ``min_distance_m`` from where it left, as
in the thesis; or, for a predictor with ``departure_m``, from where it rested inside the
area it is setting off from, so the target can be named before the hand leaves).

It emits ``area``, ``motion`` and ``prediction`` events. A prediction belongs to one
reach: it is withdrawn when the hand enters an area, a departure is called off, or one
more ``max_motion_s`` after the motion timed out (the origin is forgotten at the timeout
itself), so every reach starts undecided. Samples that jump off the hand's track are
held back before any of this sees them (reachflow.continuity).
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from reachflow.clock import Clock, Timer
from reachflow.components import EmitFn
from reachflow.continuity import ContinuityGate
from reachflow.geometry import area_containing
from reachflow.learner import Learner
from reachflow.prediction.handstate import HandState
from reachflow.samples import HandSample

if TYPE_CHECKING:
    from reachflow.prediction import Predictor
    from reachflow.workcell.model import Workcell

Point = tuple[float, float, float]


class TtlBuffer:
    """Valid samples of the last ``ttl_s`` seconds, oldest first.

    Pruning happens whenever the buffer is touched, against the run's clock: the
    observable contents are what a separate periodic pruning task (as in the thesis)
    would leave at that moment. Arrays are built only when a predictor asks for them.
    """

    def __init__(self, ttl_s: float) -> None:
        self.ttl_s = ttl_s
        self._items: deque[tuple[float, Point]] = deque()

    def append(self, t: float, point: Point) -> None:
        self._items.append((t, point))

    def prune(self, now: float) -> None:
        horizon = now - self.ttl_s
        items = self._items
        while items and items[0][0] < horizon:
            items.popleft()

    def __len__(self) -> int:
        return len(self._items)

    def times(self) -> np.ndarray:
        return np.fromiter((t for t, _ in self._items), dtype=float, count=len(self._items))

    def positions(self) -> np.ndarray:
        if not self._items:
            return np.empty((0, 3))
        return np.array([p for _, p in self._items], dtype=float)


REST_WINDOW_S = 0.5
"""The hand's rest point in an area is the median of its samples over this span."""
REST_MIN_SAMPLES = 3
SETTLE_S = 0.3
"""A departure can start only this long after the hand entered the area."""
STALL_S = 0.3
"""A departure that gets no further from the rest point for this long is called off."""
STALL_PROGRESS_M = 0.01
"""Getting further than this counts as progress (less is jitter)."""


def _eta(eta: float | None) -> float | None:
    """An ETA as events carry it: rounded to the millisecond; None when there is none."""
    return round(float(eta), 3) if eta is not None else None


def _horizontal_distance(a: Point, b: Point) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


class Stay:
    """The samples of the hand's current stay inside an area, the last REST_WINDOW_S.

    The rest point is the per-axis median of all but the last two of them; it is asked
    for on every sample inside an area, so each axis's values are kept sorted as samples
    come and go (a binary search and a short move per sample, instead of building and
    sorting arrays): the departure check costs the same whatever the stay's length.
    """

    def __init__(self) -> None:
        self.samples: deque[tuple[float, Point]] = deque()
        self._sorted: tuple[list[float], list[float], list[float]] = ([], [], [])
        """Per axis, the sorted coordinates of every sample but the last two."""

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, index: int) -> tuple[float, Point]:
        return self.samples[index]

    def restart(self, t: float, point: Point) -> None:
        """A new stay, beginning with this sample."""
        self.clear()
        self.append(t, point)

    def clear(self) -> None:
        self.samples.clear()
        for values in self._sorted:
            values.clear()

    def append(self, t: float, point: Point) -> None:
        samples = self.samples
        if len(samples) >= 2:  # the one before last joins the rest point's samples
            for values, value in zip(self._sorted, samples[-2][1], strict=True):
                bisect.insort(values, value)
        samples.append((t, point))

    def prune(self, horizon: float) -> None:
        """Forget samples older than ``horizon``, keeping at least the last two."""
        samples = self.samples
        while len(samples) > 2 and samples[0][0] < horizon:
            _, old = samples.popleft()
            for values, value in zip(self._sorted, old, strict=True):
                del values[bisect.bisect_left(values, value)]

    def rest_point(self) -> Point:
        """Where the hand rests: the per-axis median of all samples but the last two
        (robust to an outlier); needs at least three samples."""
        x, y, z = (_median(values) for values in self._sorted)
        return (x, y, z)

    def mean_of_last_two(self) -> Point:
        (_, a), (_, b) = self.samples[-2], self.samples[-1]
        return ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2)


def _median(values: list[float]) -> float:
    """The median of sorted ``values``, as numpy's (the mean of the two middle ones for an
    even count)."""
    n = len(values)
    middle = n // 2
    if n % 2:
        return float(values[middle])
    return float((values[middle - 1] + values[middle]) / 2)


@dataclass
class _Departure:
    """A reach that started inside its origin area (``Predictor.departure_m``)."""

    rest: Point
    furthest: float
    furthest_t: float
    called_off_below: float
    """Back within this of the rest point: the hand stayed after all."""


class Tracker:
    """Turns hand samples into area, motion and prediction events."""

    def __init__(
        self,
        workcell: Workcell,
        predictor: Predictor | None,
        clock: Clock,
        emit: EmitFn,
        *,
        learn: bool = True,
        learner: Learner | None = None,
    ) -> None:
        """``learner`` runs the predictor's fits (a run gives one with a worker thread and
        the library's saver); without one, fits run inline, in step, and nothing is
        saved."""
        self._areas = list(workcell.areas.values())
        self._tracking = workcell.tracking
        self._predictor = predictor
        self._clock = clock
        self._emit = emit
        self._learn = learn
        if learner is None and predictor is not None:
            learner = Learner(predictor, emit, in_step=True, thread=False)
        self._learner = learner
        self.buffer = TtlBuffer(workcell.tracking.ttl_s)

        self.current: str | None = None
        """The area the hand is in now, or None between areas."""
        self.previous: str | None = None
        """The area the current reach started from; None once the motion timed out."""
        self._last_inside: tuple[float, Point] | None = None
        self._reach: list[tuple[float, Point]] | None = None
        self._motion_timer: Timer | None = None
        self._decision: str | None = None
        self._likely: frozenset[str] = frozenset()
        """Areas whose calibrated probability stands at ``reactions.pause_probability`` or
        more (empty while that option is 0): a change is emitted like a new target."""
        self._pause_p = workcell.reactions.pause_probability
        self._min_distance = workcell.tracking.min_distance_m * (
            float(predictor.min_distance_scale) if predictor is not None else 1.0
        )
        """MIN_DIST as the method wants it (``Predictor.min_distance_scale``)."""
        self._gate_passed = False
        """The current reach has been ``min_distance_m`` from its start (MIN_DIST)."""
        self._departure_m = predictor.departure_m if predictor is not None else None
        self._onset: HandState | None = None
        """With ``Predictor.departure_onset``: the hand-state estimator over the stay,
        whose motion onset starts a reach before the hand is ``departure_m`` out."""
        if self._departure_m is not None and predictor is not None and predictor.departure_onset:
            self._onset = HandState()
        self._continuity = (
            ContinuityGate(jump_m=self._tracking.jump_m, hold_s=self._tracking.jump_hold_s)
            if self._tracking.jump_m > 0.0
            else None
        )
        """Holds back runs of samples that jump off the hand's track (reachflow.continuity)."""
        self._stay = Stay()
        """Samples of the current stay inside an area (the last REST_WINDOW_S)."""
        self._stay_since = 0.0
        self._departure: _Departure | None = None

    def figures(self) -> dict[str, int]:
        """For the run's summary: samples dropped as jumps off the hand's track."""
        if self._continuity is None:
            return {}
        return {"jumped_samples": self._continuity.held_back}

    # ----------------------------------------------------------------- samples

    def observe(self, sample: HandSample) -> None:
        self._emit(
            "hand",
            position=list(sample.position) if sample.position is not None else None,
            confidence=sample.confidence,
        )
        if sample.position is None:
            return
        point = sample.position
        if self._continuity is not None and not self._continuity.accept(sample.t, point):
            return
        self.buffer.append(sample.t, point)
        self.buffer.prune(sample.t)
        area = area_containing(self._areas, point)
        name = area.name if area is not None else None
        if name != self.current:
            self._change_area(sample.t, point, name)
        elif name is not None:
            self._last_inside = (sample.t, point)
            if self._departure_m is not None:
                self._inside(sample.t, point, name)
        elif self._reach is not None:
            self._between_areas(sample.t, point)

    def _change_area(self, t: float, point: Point, new: str | None) -> None:
        old = self.current
        left_t = self._last_inside[0] if old is not None and self._last_inside else None
        self._emit("area", area=new, left=old, left_t=left_t)
        if old is not None:
            self._leave(old)
        self.current = new
        if new is not None:
            self._enter(t, point, new)
        elif self._reach is not None:
            self._between_areas(t, point)

    def _leave(self, area: str) -> None:
        assert self._last_inside is not None
        t_leave, exit_point = self._last_inside
        self.previous = area
        departed = self._departure is not None
        self._departure = None
        self._cancel_motion_timer()
        self._motion_timer = self._clock.call_at(
            t_leave + self._tracking.max_motion_s, self._motion_timed_out
        )
        started = departed or self._start_at_rest(area)  # departed: the reach goes on
        self._stay.clear()
        if not started:
            self._begin(area, t_leave, exit_point, [])

    def _enter(self, t: float, point: Point, area: str) -> None:
        self._cancel_motion_timer()
        reach, origin = self._reach, self.previous
        self._end_reach()
        if reach is not None and origin is not None and origin != area:
            reach.append((t, point))
            self._complete_motion(origin, area, reach)
        self.previous = area
        self._last_inside = (t, point)
        self._stay.restart(t, point)
        self._stay_since = t
        if self._onset is not None:
            self._onset.start(t, np.asarray(point, dtype=float))

    def _between_areas(self, t: float, point: Point) -> None:
        assert self._reach is not None
        if self.previous is not None:  # after a motion timeout nothing is learnt
            self._reach.append((t, point))
        if self._predictor is None:
            return
        self._predict(t, point, self.previous)

    def _predict(self, t: float, point: Point, origin: str | None) -> None:
        """One sample of the current reach: update the predictor, emit a changed decision.

        Gated by MIN_DIST: nothing is named until the hand has been ``min_distance_m``
        (times the method's ``min_distance_scale``) from where the reach started; the gate
        then stays open for the reach, so jitter at its edge does not withdraw and renew
        the decision. With ``reactions.pause_probability`` an event is also emitted when
        the set of areas at that calibrated probability changes: a robot that pauses on
        P(its area) must hear of it when it happens, not at the next change of target.
        """
        assert self._predictor is not None and self._reach is not None
        decision = self._predictor.update(t, np.asarray(point, dtype=float), self.buffer)
        if not self._gate_passed:
            self._gate_passed = math.dist(point, self._reach[0][1]) >= self._min_distance
        target = decision.target if self._gate_passed else None
        calibrated = decision.probabilities
        if calibrated is None:  # a method with scores only
            calibrated = decision.scores
        likely = self._likely
        if self._pause_p > 0.0:
            likely = frozenset(
                a for a, p in calibrated.items() if self._gate_passed and p >= self._pause_p
            )
        if target != self._decision or likely != self._likely:
            self._decision, self._likely = target, likely
            self._emit(
                "prediction",
                origin=origin,
                target=target,
                scores={k: round(float(v), 4) for k, v in decision.scores.items()},
                eta_s=_eta(decision.eta_s) if target is not None else None,
                probabilities={k: round(float(v), 4) for k, v in calibrated.items()},
                # a robot holding an area at pause_probability needs its hand's arrival
                # too (whether a retreat clears the slot in time), not only the target's
                etas={a: _eta(self._predictor.eta_to(a)) for a in sorted(likely)},
            )

    # --------------------------------------------------------------- departures

    def _inside(self, t: float, point: Point, area: str) -> None:
        """A sample inside the area the hand stays in: is it setting off on a reach?

        The hand rests at the median of its recent samples in the area (once it has been
        there for SETTLE_S, so an arrival still gliding inwards is not a departure).
        Distances are horizontal and measured from the mean of the last two samples, so
        that 1-2 cm of sensor jitter (and a hand lifting a part) does not look like a
        reach. When that mean and the last sample are both ``departure_m`` from the rest
        point, the last sample further out than the one before, the reach starts at the
        rest point: the predictor sees it from there and may name the target before the
        hand leaves the area. A departure that gets no further for STALL_S, or comes
        back to the rest point, is called off and its decision withdrawn.
        """
        assert self._departure_m is not None
        stay = self._stay
        stay.append(t, point)
        stay.prune(t - REST_WINDOW_S)
        departure = self._departure
        if departure is not None:
            assert self._reach is not None
            self._reach.append((t, point))
            distance = _horizontal_distance(stay.mean_of_last_two(), departure.rest)
            if distance > departure.furthest + STALL_PROGRESS_M:
                departure.furthest, departure.furthest_t = distance, t
            if distance < departure.called_off_below or t - departure.furthest_t > STALL_S:
                self._call_off_departure(t, point)
                return
            if self._predictor is not None:
                self._predict(t, point, area)
            return
        onset = self._onset
        if onset is not None:
            onset.update(t, np.asarray(point, dtype=float))
        if t - self._stay_since < SETTLE_S or len(stay) < REST_MIN_SAMPLES + 2:
            return
        rest = stay.rest_point()
        (t_rest, _), (t_before, before), (_, last) = stay[-3], stay[-2], stay[-1]
        smoothed = _horizontal_distance(stay.mean_of_last_two(), rest)
        d_before, d_last = _horizontal_distance(before, rest), _horizontal_distance(last, rest)
        needed = self._departure_m
        if onset is not None and onset.onset_t is not None:
            needed = min(needed, onset.move_m)  # the estimator says the hand set off
        if smoothed < needed or d_last < needed or d_last <= d_before:
            return
        self._departure = _Departure(
            rest=rest, furthest=smoothed, furthest_t=t, called_off_below=0.5 * needed
        )
        self._begin(area, t_rest, rest, [(t_before, before), (t, last)])
        if self._predictor is not None:
            self._predictor.update(t_before, np.asarray(before, dtype=float), self.buffer)
            self._predict(t, last, area)

    def _start_at_rest(self, area: str) -> bool:
        """The hand left too fast for a departure to be seen inside the area (one sample or
        none on the way out): start the reach at its rest point anyway, so MIN_DIST counts
        from where it set off. The samples it moved out on belong to the reach (learning
        sees them) but are not shown to the predictor: a velocity from the rest point to
        one such sample is mostly jitter, and feeding them made confident wrong calls
        (measured: dense-15cm wrong 8.5 -> 9.4 %, qc-short in time 97.1 -> 95.1 %).
        False when there is no rest point (no departures, or too short a stay)."""
        stay = self._stay
        if self._departure_m is None or len(stay) < REST_MIN_SAMPLES + 1:
            return False
        if stay[-1][0] - self._stay_since < SETTLE_S:
            return False
        rest = stay.rest_point()
        last_two = [stay[-2], stay[-1]]
        tail = [s for s in last_two if _horizontal_distance(s[1], rest) >= 0.5 * self._departure_m]
        self._begin(area, stay[-len(tail) - 1][0], rest, tail)
        return True

    def _begin(
        self, area: str, t: float, start: Point, samples: list[tuple[float, Point]]
    ) -> None:
        """A reach from ``area`` starts at ``start`` (time ``t``) with ``samples`` already
        on its way (recorded for learning; whether the predictor sees them is the
        caller's choice), and the predictor begins there."""
        self._reach = [(t, start), *samples]
        self._gate_passed = False
        if self._learner is not None:
            self._learner.sync(area)  # the one point where learnt classes join the library
        if self._predictor is not None:
            self._predictor.begin_reach(area, t, np.asarray(start, dtype=float))

    def _call_off_departure(self, t: float, point: Point) -> None:
        """The hand stayed in the area after all: no reach, and no decision stands."""
        self._departure = None
        self._reach = None
        self._stay.restart(t, point)
        self._stay_since = t - SETTLE_S  # it is at rest already; a new departure may follow
        if self._onset is not None:
            self._onset.start(t, np.asarray(point, dtype=float))
        self._end_reach()

    # ----------------------------------------------------------------- motions

    def _complete_motion(self, origin: str, target: str, reach: list[tuple[float, Point]]) -> None:
        """Plan the motion's learning here; its fit runs on the learner (see _begin)."""
        learnt = False
        if self._learn and self._predictor is not None and self._learner is not None:
            times = np.fromiter((s[0] for s in reach), dtype=float, count=len(reach))
            positions = np.array([s[1] for s in reach], dtype=float)
            job = self._predictor.learning_job(origin, target, times, positions)
            learnt = job.new_class
            self._learner.submit(job)
        self._emit("motion", origin=origin, target=target, learnt=learnt)

    def _motion_timed_out(self) -> None:
        """The hand wandered too long between areas: forget where the reach started.

        No motion is recorded until the hand enters an area again (thesis 4.3.2), so the
        reach's samples are dropped. Its prediction goes on for one more
        ``max_motion_s`` (events name no origin from here): the hand may still be on its
        way, and the call standing may be right. Withdrawing it at once left the real
        right wrist's wanders of 3-4 s, hovering by spot1 with spot1 named, to end in
        spot1 unannounced. After that the reach ends, so a call cannot hold a robot
        for ever while the hand rests somewhere between areas."""
        self._motion_timer = None
        if self.current is not None:
            return
        if self.previous is None or self._reach is None:
            self._end_reach()
            return
        self.previous = None
        del self._reach[1:]  # kept: where it started, for MIN_DIST
        self._motion_timer = self._clock.call_later(
            self._tracking.max_motion_s, self._motion_timed_out
        )

    def _end_reach(self) -> None:
        self._reach = None
        if self._predictor is not None:
            self._predictor.end_reach()
        if self._decision is not None or self._likely:
            self._decision, self._likely = None, frozenset()
            self._emit(
                "prediction", origin=self.previous, target=None, scores={}, eta_s=None,
                probabilities={},
            )

    def _cancel_motion_timer(self) -> None:
        if self._motion_timer is not None:
            self._motion_timer.cancel()
            self._motion_timer = None
