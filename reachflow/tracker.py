"""The trajectory manager (thesis 4.3.2): where the hand is, and which reach it is in.

The tracker keeps recent hand positions for a time-to-live, knows the area the hand is
in and the one it came from, segments motions between areas with a motion timeout, and
decides when the motion library learns (a completed motion) and when it predicts (the
hand is between areas and has moved at least ``min_distance_m`` from where it left).

It emits ``area``, ``motion`` and ``prediction`` events. A prediction belongs to one
reach: it is withdrawn when the hand enters an area or the motion times out, so every
reach starts undecided.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from reachflow.clock import Clock, Timer
from reachflow.components import EmitFn
from reachflow.geometry import area_containing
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
        on_learnt: Callable[[], None] | None = None,
    ) -> None:
        self._areas = list(workcell.areas.values())
        self._tracking = workcell.tracking
        self._predictor = predictor
        self._clock = clock
        self._emit = emit
        self._learn = learn
        self._on_learnt = on_learnt
        self.buffer = TtlBuffer(workcell.tracking.ttl_s)

        self.current: str | None = None
        """The area the hand is in now, or None between areas."""
        self.previous: str | None = None
        """The area the current reach started from; None once the motion timed out."""
        self._last_inside: tuple[float, Point] | None = None
        self._reach: list[tuple[float, Point]] | None = None
        self._motion_timer: Timer | None = None
        self._decision: str | None = None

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
        self.buffer.append(sample.t, point)
        self.buffer.prune(sample.t)
        area = area_containing(self._areas, point)
        name = area.name if area is not None else None
        if name != self.current:
            self._change_area(sample.t, point, name)
        elif name is not None:
            self._last_inside = (sample.t, point)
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
        self._reach = [self._last_inside]
        self._cancel_motion_timer()
        self._motion_timer = self._clock.call_at(
            t_leave + self._tracking.max_motion_s, self._motion_timed_out
        )
        if self._predictor is not None:
            self._predictor.begin_reach(area, t_leave, np.asarray(exit_point, dtype=float))

    def _enter(self, t: float, point: Point, area: str) -> None:
        self._cancel_motion_timer()
        reach, origin = self._reach, self.previous
        self._end_reach()
        if reach is not None and origin is not None and origin != area:
            reach.append((t, point))
            self._complete_motion(origin, area, reach)
        self.previous = area
        self._last_inside = (t, point)

    def _between_areas(self, t: float, point: Point) -> None:
        assert self._reach is not None
        self._reach.append((t, point))
        if self._predictor is None or self.previous is None:
            return
        decision = self._predictor.update(t, np.asarray(point, dtype=float), self.buffer)
        moved = math.dist(point, self._reach[0][1])
        target = decision.target if moved >= self._tracking.min_distance_m else None
        if target != self._decision:
            self._decision = target
            self._emit(
                "prediction",
                origin=self.previous,
                target=target,
                scores={k: round(float(v), 4) for k, v in decision.scores.items()},
            )

    # ----------------------------------------------------------------- motions

    def _complete_motion(self, origin: str, target: str, reach: list[tuple[float, Point]]) -> None:
        learnt = False
        if self._learn and self._predictor is not None:
            times = np.fromiter((s[0] for s in reach), dtype=float, count=len(reach))
            positions = np.array([s[1] for s in reach], dtype=float)
            learnt = self._predictor.learn(origin, target, times, positions)
            if self._on_learnt is not None and self._predictor.library.dirty:
                self._on_learnt()
        self._emit("motion", origin=origin, target=target, learnt=learnt)

    def _motion_timed_out(self) -> None:
        """The hand wandered too long between areas: forget where the reach started."""
        self._motion_timer = None
        if self.current is None:
            self.previous = None
            self._end_reach()

    def _end_reach(self) -> None:
        self._reach = None
        if self._predictor is not None:
            self._predictor.end_reach()
        if self._decision is not None:
            self._decision = None
            self._emit("prediction", origin=self.previous, target=None, scores={})

    def _cancel_motion_timer(self) -> None:
        if self._motion_timer is not None:
            self._motion_timer.cancel()
            self._motion_timer = None
