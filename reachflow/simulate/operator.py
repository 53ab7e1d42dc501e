"""The simulated operator: where the hand truly is, at any time, over a whole session.

:func:`plan_operator` strings dwells and reaches together along a visit order. The
result is noise-free and continuous (:meth:`OperatorPlan.position` takes any times), so
the sensor model can sample it irregularly and a physics simulator can drive a hand model
with it at its own step.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from reachflow.geometry import Area
from reachflow.simulate.params import OperatorParams
from reachflow.simulate.paths import (
    CHECK_STEP_S,
    DwellPath,
    PathStyle,
    ReachPath,
    draw_style,
    endpoint_in,
    inside,
    plan_dwell,
    plan_reach,
    vary_style,
)
from reachflow.simulate.sequence import visit_order


class Visit(NamedTuple):
    """The hand entered ``area`` at ``t_enter`` (ground truth, from the noise-free path)."""

    t_enter: float
    area: str


@dataclass(frozen=True)
class ReachRecord:
    """One reach as the operator made it (ground truth, noise-free)."""

    origin: str
    target: str
    t_start: float
    """The hand starts moving (end of the dwell in ``origin``)."""
    t_leave: float
    """Last instant inside ``origin``."""
    t_enter: float
    """First instant inside ``target``."""
    t_end: float
    """The hand comes to rest in ``target``."""
    distance_m: float
    lift_m: float
    clear: bool
    """False when the path could not be kept clear of the areas it passes (areas too close)."""


@dataclass(frozen=True)
class Segment:
    t0: float
    path: DwellPath | ReachPath

    @property
    def t1(self) -> float:
        return self.t0 + self.path.duration


@dataclass
class OperatorPlan:
    """A whole session of the operator's hand, noise-free."""

    segments: list[Segment]
    visits: list[Visit]
    reaches: list[ReachRecord] = field(default_factory=list)

    @property
    def duration(self) -> float:
        return self.segments[-1].t1 if self.segments else 0.0

    def position(self, times: np.ndarray) -> np.ndarray:
        """Hand positions (N, 3) at ``times`` (seconds; clamped to the session)."""
        times = np.clip(np.asarray(times, dtype=float), 0.0, self.duration)
        starts = np.array([s.t0 for s in self.segments])
        which = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(starts) - 1)
        out = np.empty((len(times), 3))
        for i in np.unique(which):
            mask = which == i
            segment = self.segments[i]
            out[mask] = segment.path.at(times[mask] - segment.t0)
        return out


def plan_operator(
    areas: Mapping[str, Area],
    reaches: int,
    rng: np.random.Generator,
    params: OperatorParams,
    sequence: str | Sequence[str] = "task",
) -> OperatorPlan:
    """Dwell in the first area, then ``reaches`` reaches along the visit order, each
    followed by a dwell in its target."""
    order = visit_order(areas, reaches, rng, sequence)
    first = areas[order[0]]
    dwell = plan_dwell(first, endpoint_in(first, rng), rng, params)
    plan = OperatorPlan(segments=[Segment(0.0, dwell)], visits=[Visit(0.0, order[0])])
    t = dwell.duration
    habits: dict[tuple[str, str], PathStyle] = {}
    for origin_name, target_name in itertools.pairwise(order):
        origin, target = areas[origin_name], areas[target_name]
        others = [a for n, a in areas.items() if n not in (origin_name, target_name)]
        start = plan.segments[-1].path.at(plan.segments[-1].path.duration)[0]
        end = endpoint_in(target, rng)
        style = _style(habits, (origin_name, target_name), start, end, rng, params)
        reach = plan_reach(origin, target, start, end, others, rng, params, style)
        t_leave, t_enter = _crossings(reach, origin, target)
        plan.segments.append(Segment(t, reach))
        plan.visits.append(Visit(t + t_enter, target_name))
        plan.reaches.append(
            ReachRecord(
                origin=origin_name,
                target=target_name,
                t_start=t,
                t_leave=t + t_leave,
                t_enter=t + t_enter,
                t_end=t + reach.duration,
                distance_m=origin.horizontal_distance(target),
                lift_m=reach.lift,
                clear=reach.clear,
            )
        )
        t += reach.duration
        dwell = plan_dwell(target, reach.end, rng, params)
        plan.segments.append(Segment(t, dwell))
        t += dwell.duration
    return plan


def _style(
    habits: dict[tuple[str, str], PathStyle],
    pair: tuple[str, str],
    start: np.ndarray,
    end: np.ndarray,
    rng: np.random.Generator,
    params: OperatorParams,
) -> PathStyle | None:
    """The shape of this reach: None (drawn afresh) for random paths; with persistent
    paths the pair's habit (drawn on its first reach), varied by ``path_spread``."""
    if params.paths == "random":
        return None
    habit = habits.get(pair)
    if habit is None:
        distance = float(np.hypot(*(np.asarray(end)[:2] - np.asarray(start)[:2])))
        habit = habits[pair] = draw_style(distance, rng, params)
        return habit
    return vary_style(habit, rng, params.path_spread)


def _crossings(reach: ReachPath, origin: Area, target: Area) -> tuple[float, float]:
    """Last instant inside ``origin`` and first inside ``target``, to the check step."""
    times = np.arange(0.0, reach.duration + CHECK_STEP_S, CHECK_STEP_S)
    times[-1] = min(times[-1], reach.duration)
    points = reach.at(times)
    in_target = np.flatnonzero(inside(target, points))
    enter = int(in_target[0]) if len(in_target) else len(times) - 1
    in_origin = np.flatnonzero(inside(origin, points[:enter]))
    leave = int(in_origin[-1]) if len(in_origin) else 0
    return float(times[leave]), float(times[enter])
