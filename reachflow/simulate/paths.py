"""The operator's hand paths: minimum-jerk reaches that pass above other areas, and dwells.

Pure geometry and timing, no noise and no I/O: the sensor model samples these paths, and
a physics simulator can move a hand model along them at its own rate.

A reach is built from three smooth profiles over normalised time tau in [0, 1]:

- horizontal progress along the line between the endpoints: minimum-jerk, starting a
  little after tau = 0 (the hand lifts first) and ending a little before tau = 1 (it
  comes down onto the target), with a sideways bow that vanishes at both ends;
- height: the line between the endpoint heights plus a lift that rises and falls with
  minimum-jerk profiles, flat on top when the path must stay above other areas.

Minimum-jerk gives the bell-shaped speed of human reaches (Flash & Hogan, 1985): zero
velocity and acceleration at both ends, peak speed near the middle.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from reachflow.geometry import Area
from reachflow.simulate.params import OperatorParams

CHECK_STEP_S = 0.002
"""Time step at which a planned path is checked against other areas' cylinders."""

MAX_ROUTING_STEPS = 12
"""How many times a reach is re-shaped (higher, steeper) before it is accepted as is."""

CLIMB_SLOWDOWN_PER_M = 2.0
"""A reach whose lift is raised by h metres to pass above an area takes (1 + 2h) times longer."""

RESHAPE_SLOWDOWN = 1.05
"""Each re-shaping makes the reach this much slower (steeper lifts are done slower)."""

ENDPOINT_SPREAD = 0.25
"""Reach endpoints lie within this fraction of the area's radius from its centre."""


def min_jerk(s: np.ndarray | float) -> np.ndarray:
    """The minimum-jerk position profile 10s³ − 15s⁴ + 6s⁵ on [0, 1], clamped outside."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


def inside(area: Area, points: np.ndarray) -> np.ndarray:
    """Vectorised :meth:`Area.contains` for an (N, 3) array of points."""
    c = np.asarray(area.center)
    horizontal = np.hypot(points[:, 0] - c[0], points[:, 1] - c[1])
    return (horizontal <= area.radius) & (np.abs(points[:, 2] - c[2]) <= area.height)


@dataclass(frozen=True)
class ReachPath:
    """One reach from ``start`` to ``end`` (both (3,) arrays) taking ``duration`` seconds."""

    start: np.ndarray
    end: np.ndarray
    duration: float
    lift: float
    """Height added on top of the line between the endpoint heights (metres)."""
    bow: float
    """Signed sideways offset at the middle of the path (metres, left of travel > 0)."""
    rise: float
    """Share of the reach over which the lift rises (and ``fall``: falls)."""
    fall: float
    lead_in: float
    """Share of the reach before horizontal motion starts (and ``lead_out``: after it ends)."""
    lead_out: float
    passes_over: tuple[str, ...] = ()
    """Other areas the path passes above; its lift was raised to clear them."""
    reshaped: int = 0
    """How many times the shape was made higher and steeper to pass above other areas."""
    clear: bool = True
    """False when no shape tried stayed clear of every other area (areas too close)."""

    def at(self, t: np.ndarray | float) -> np.ndarray:
        """Hand positions (N, 3) at times ``t`` seconds after the reach started."""
        tau = np.atleast_1d(np.asarray(t, dtype=float)) / self.duration
        span = max(1e-9, 1.0 - self.lead_in - self.lead_out)
        g = min_jerk((tau - self.lead_in) / span)
        delta = self.end[:2] - self.start[:2]
        distance = float(np.hypot(*delta))
        side = np.array([-delta[1], delta[0]]) / distance if distance > 1e-9 else np.array([0, 1])
        xy = self.start[:2] + np.outer(g, delta) + np.outer(self.bow * np.sin(np.pi * g), side)
        bump = min_jerk(tau / self.rise) * min_jerk((1.0 - tau) / self.fall)
        z = self.start[2] + (self.end[2] - self.start[2]) * min_jerk(tau) + self.lift * bump
        return np.column_stack([xy, z])


@dataclass(frozen=True)
class DwellPath:
    """The hand inside an area: a slow wander around ``point`` (picking, placing)."""

    point: np.ndarray
    duration: float
    directions: np.ndarray
    """(2, 3) wander directions, scaled to their amplitudes."""
    frequencies: np.ndarray
    """(2,) Hz."""

    def at(self, t: np.ndarray | float) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        # (1 − cos) terms start at the point with zero velocity, like the reach ended.
        weights = 0.5 * (1.0 - np.cos(2.0 * np.pi * np.outer(t, self.frequencies)))
        return self.point + weights @ self.directions

    @property
    def end(self) -> np.ndarray:
        return self.at(self.duration)[0]


def endpoint_in(area: Area, rng: np.random.Generator) -> np.ndarray:
    """A point well inside ``area``: near its centre horizontally, near its mid-height."""
    angle = rng.uniform(0.0, 2.0 * np.pi)
    r = area.radius * ENDPOINT_SPREAD * np.sqrt(rng.uniform())
    cx, cy, cz = area.center
    z = cz + rng.uniform(-0.3, 0.3) * area.height
    return np.array([cx + r * np.cos(angle), cy + r * np.sin(angle), z])


def plan_dwell(
    area: Area, point: np.ndarray, rng: np.random.Generator, params: OperatorParams
) -> DwellPath:
    """A dwell at ``point`` that stays inside ``area`` (its wander is capped by the radius)."""
    duration = rng.uniform(*params.dwell_s)
    amplitude = min(params.dwell_motion_m, 0.15 * area.radius)
    directions = rng.normal(size=(2, 3)) * np.array([1.0, 1.0, 0.5])
    norms = np.linalg.norm(directions, axis=1, keepdims=True)
    directions = directions / np.maximum(norms, 1e-9) * (amplitude * rng.uniform(0.3, 0.5, (2, 1)))
    frequencies = rng.uniform(0.3, 1.2, size=2)
    return DwellPath(np.asarray(point, float), duration, directions, frequencies)


def reach_duration(distance: float, rng: np.random.Generator, params: OperatorParams) -> float:
    """Longer reaches take longer (Fitts): ``reach_s`` low at 0.1 m, high at 0.9 m."""
    low, high = params.reach_s
    share = float(np.clip((distance - 0.1) / 0.8, 0.0, 1.0))
    spread = rng.uniform(1.0 - params.reach_spread, 1.0 + params.reach_spread)
    return (low + (high - low) * share) * spread


@dataclass(frozen=True)
class PathStyle:
    """The shape of a reach before it is routed around other areas: what a person keeps
    when they repeat the same reach (persistent paths), or draws afresh (random)."""

    duration: float
    lift: float
    bow_share: float
    """Signed sideways offset at the middle as a share of the reach's length."""
    rise: float
    fall: float
    lead_in: float
    lead_out: float


def draw_style(distance: float, rng: np.random.Generator, params: OperatorParams) -> PathStyle:
    """A reach shape at random within ``params`` for a reach of ``distance`` metres."""
    lift_low, lift_high = params.lift_m
    return PathStyle(
        duration=reach_duration(distance, rng, params),
        lift=rng.uniform(lift_low, max(lift_low, min(lift_high, 0.35 * distance))),
        bow_share=rng.choice([-1.0, 1.0]) * rng.uniform(*params.bow),
        rise=rng.uniform(0.4, 0.5),
        fall=rng.uniform(0.4, 0.5),
        lead_in=rng.uniform(0.0, 0.1),
        lead_out=rng.uniform(0.05, 0.15),
    )


BOW_SPREAD_FLOOR = 0.02
"""A repeated reach's bow varies by ``path_spread`` × (|bow| + this): a habitually
straight path still wanders sideways a little from reach to reach."""


def vary_style(style: PathStyle, rng: np.random.Generator, spread: float) -> PathStyle:
    """The same reach done again: duration, lift and bow varied by ``spread`` (relative
    std), the timing shares by a tenth of that; the lift stays non-negative."""

    def jiggle(value: float, relative: float) -> float:
        return value * (1.0 + relative * float(rng.normal()))

    bow = style.bow_share + spread * (abs(style.bow_share) + BOW_SPREAD_FLOOR) * rng.normal()
    return PathStyle(
        duration=max(0.2, jiggle(style.duration, spread)),
        lift=max(0.0, jiggle(style.lift, spread)),
        bow_share=float(bow),
        rise=float(np.clip(jiggle(style.rise, 0.1 * spread), 0.1, 0.6)),
        fall=float(np.clip(jiggle(style.fall, 0.1 * spread), 0.1, 0.6)),
        lead_in=float(np.clip(jiggle(style.lead_in, 0.1 * spread), 0.0, 0.3)),
        lead_out=float(np.clip(jiggle(style.lead_out, 0.1 * spread), 0.0, 0.3)),
    )


def plan_reach(
    origin: Area,
    target: Area,
    start: np.ndarray,
    end: np.ndarray,
    others: Sequence[Area],
    rng: np.random.Generator,
    params: OperatorParams,
    style: PathStyle | None = None,
) -> ReachPath:
    """A human-like reach from ``start`` (in ``origin``) to ``end`` (in ``target``).

    The path is shaped by ``style`` (drawn at random within ``params`` when None), then
    re-shaped until it stays ``clearance_m`` clear of every area in ``others``: higher
    first, then with a steeper rise and fall and the horizontal motion confined to the
    top of the lift, which is how people carry something over obstacles on a bench.
    """
    start = np.asarray(start, float)
    end = np.asarray(end, float)
    distance = float(np.hypot(*(end[:2] - start[:2])))
    if style is None:
        style = draw_style(distance, rng, params)
    path = ReachPath(
        start=start,
        end=end,
        duration=style.duration,
        lift=style.lift,
        bow=style.bow_share * distance,
        rise=style.rise,
        fall=style.fall,
        lead_in=style.lead_in,
        lead_out=style.lead_out,
    )
    # The horizontal shape depends neither on timing nor on lift: find the areas it
    # passes over and lift at least high enough to clear them, taking longer to do so.
    over = _passed_over(path.at(_check_times(path)), origin, target, others, params.clearance_m)
    if over:
        needed = max(a.center[2] + a.height + params.clearance_m for a in over)
        lift = max(path.lift, needed - min(start[2], end[2]) + 0.005)
        path = replace(
            path,
            lift=lift,
            duration=path.duration * (1.0 + CLIMB_SLOWDOWN_PER_M * (lift - path.lift)),
            passes_over=tuple(a.name for a in over),
        )
    for step in range(MAX_ROUTING_STEPS):
        points = path.at(_check_times(path))
        if not _violates(points, origin, target, over, params.clearance_m):
            return replace(path, reshaped=step)
        path = _steeper(path)
    return replace(path, reshaped=MAX_ROUTING_STEPS, clear=False)


def _steeper(path: ReachPath) -> ReachPath:
    """Rise and fall faster and confine the horizontal motion to the top of the lift.

    The horizontal motion keeps its speed while squeezed into a shorter share of the
    reach, and a steeper lift is made a little slower, so speeds stay human.
    """
    span = 1.0 - path.lead_in - path.lead_out
    lead_in, lead_out = min(0.3, path.lead_in + 0.03), min(0.3, path.lead_out + 0.03)
    return replace(
        path,
        rise=max(0.1, path.rise * 0.85),
        fall=max(0.1, path.fall * 0.85),
        lead_in=lead_in,
        lead_out=lead_out,
        lift=path.lift + 0.01,
        duration=path.duration * RESHAPE_SLOWDOWN * span / (1.0 - lead_in - lead_out),
    )


def _check_times(path: ReachPath) -> np.ndarray:
    return np.arange(0.0, path.duration + CHECK_STEP_S, CHECK_STEP_S)


def _exempt(points: np.ndarray, origin: Area, target: Area) -> np.ndarray:
    """Points close above the reach's own areas: the hand is at its origin or target there."""
    mask = np.zeros(len(points), dtype=bool)
    for area in (origin, target):
        c = area.center
        mask |= np.hypot(points[:, 0] - c[0], points[:, 1] - c[1]) <= 0.5 * area.radius
    return mask


def _over(area: Area, points: np.ndarray, clearance: float) -> np.ndarray:
    """Points horizontally within ``area`` grown by ``clearance``."""
    c = area.center
    return np.hypot(points[:, 0] - c[0], points[:, 1] - c[1]) <= area.radius + clearance


def _passed_over(
    points: np.ndarray, origin: Area, target: Area, others: Sequence[Area], clearance: float
) -> list[Area]:
    """The areas that some point of the path is horizontally over (within ``clearance``)."""
    exempt = _exempt(points, origin, target)
    return [a for a in others if np.any(_over(a, points, clearance) & ~exempt)]


def _violates(
    points: np.ndarray, origin: Area, target: Area, others: Sequence[Area], clearance: float
) -> bool:
    exempt = _exempt(points, origin, target)
    for a in others:
        near = _over(a, points, clearance) & ~exempt
        if np.any(near & (np.abs(points[:, 2] - a.center[2]) <= a.height + clearance)):
            return True
    return False
