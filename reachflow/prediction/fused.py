"""The default prediction method: origin-filtered, per-sample mixture evidence fused with heading.

Why each piece is there (docs/prediction.md has the measurements and the ablation):

- Only classes that start in the area the hand just left are candidates: a reach from
  N cannot be a motion that starts at Left.
- Mixtures are over position only (a sample-count time index ties a class to the frame
  rate and to the demonstration's speed), learnt from cleaned, resampled reaches, and
  anchored at where this reach started.
- Evidence is accumulated one sample at a time with exponential forgetting, weighted by
  the distance the hand moved, so the cost per sample is O(classes × components), flat
  in the window length, and the same reach gives the same evidence at 10 or 30 Hz.
  One sample's log-likelihood deficit is capped, and depth outliers are gated out.
- Goal-directed heading evidence, κ·(cos θ − 1) between the hand's horizontal velocity
  and the direction it would move in on an arc from the reach's start to each
  candidate area, is added to the mixture evidence.
- A reach shape pooled over every class (progress, lateral offset and height relative
  to the start and each candidate's centre; prediction/shape.py) adds evidence that does
  not depend on one class's few reaches.
- An area is named only when its probability reaches ``margin``; it stays named until
  it falls below ``release`` (hysteresis); otherwise the decision is "undecided".
  No prediction is better than a wrong one.
- A transition prior (``prior_weight``), learnt online from the motions the operator
  completed (what usually follows this origin), adds capped log-odds to the calibrated
  ``probabilities`` a dispatcher thresholds (the base rate the evidence lacks); in the
  margin decision too only with ``prior_decides`` (measured: more wrong calls).
- Every later reach of a known class is kept (the latest ``history`` of them) and the
  class refitted from all of them (Luo & Berenson's online adaptation), so one poor
  first demonstration does not decide every later prediction.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from reachflow.prediction.base import (
    UNDECIDED,
    Decision,
    LearningJob,
    Predictor,
    SampleWindow,
    learn_now,
    probabilities,
)
from reachflow.prediction.gmm import Mixture, em_mixture, spread_along
from reachflow.prediction.handstate import HandState
from reachflow.prediction.learning import class_rng, rtg_points
from reachflow.prediction.library import MotionClass, MotionLibrary
from reachflow.prediction.options import FusedSettings
from reachflow.prediction.shape import ReachShape, ShapePool, ShapeScorer

if TYPE_CHECKING:
    from reachflow.geometry import Area

MAX_SAMPLE_WEIGHT = 2.0
"""One sample never counts for more than two reference steps (a dropout, a jittery
first velocity estimate)."""
ARC_FADE_M = 0.05
"""Below this distance from the start the arc's bend is faded out (jitter dominates)."""
DEMO_SMOOTHING_S = 0.05
"""Gaussian kernel (seconds) used when resampling a demonstration: averages out jitter
without rounding off the reach itself (a reach lasts 0.6-1.4 s)."""
OUTLIER_RUN_ACCEPTED = 3
"""After this many consecutive rejected samples the hand really is elsewhere."""
OUTLIER_SLACK_MPS = 0.5
"""How much further a sample may land from the guess per second since the last one."""
HAND_SPEED_MPS = 2.0
"""A fast reaching hand; bounds the jump of a sample while no velocity is known."""
PRIOR_FORGET = 0.9
"""Each completed motion from an origin fades the earlier ones by this: the prior
remembers about the last ten reaches from there (1/(1 - 0.9))."""
GUESS_HORIZON_S = 0.15
"""The constant-velocity guess is not extrapolated beyond this (hands decelerate)."""


class MotionFilter:
    """Recent accepted samples of one reach: rejects outliers, estimates the velocity.

    A sample is an outlier when it lands further than ``outlier_m`` (plus a slack that
    grows with the gap since the last accepted sample) from where the recent velocity
    says the hand should be: depth outliers jump 0.2-1 m along the sensor ray, while a
    real hand deviates from a constant-velocity guess by a few centimetres per frame.
    After ``OUTLIER_RUN_ACCEPTED`` rejections in a row the hand really is elsewhere and
    the filter restarts from the new sample.
    """

    def __init__(self, t: float, position: np.ndarray, *, window_s: float, outlier_m: float):
        self.window_s = window_s
        self.outlier_m = outlier_m
        self.recent: deque[tuple[float, float, float, float]] = deque()
        self.rejected = 0
        self.velocity: tuple[float, float, float] | None = None
        self._push(t, position)

    @property
    def last(self) -> tuple[float, float, float, float]:
        return self.recent[-1]

    def accept(self, t: float, position: np.ndarray) -> bool:
        """Take ``position`` at ``t`` unless it is an outlier; True when taken."""
        lt, lx, ly, lz = self.recent[-1]
        dt = t - lt
        if dt <= 0.0:
            return False
        v = self.velocity or (0.0, 0.0, 0.0)
        ahead = min(dt, GUESS_HORIZON_S)
        miss = math.dist(
            (float(position[0]), float(position[1]), float(position[2])),
            (lx + v[0] * ahead, ly + v[1] * ahead, lz + v[2] * ahead),
        )
        # without a velocity yet (the reach's first samples) the hand may be anywhere a
        # fast reach takes it; once the velocity is known only its change is unexplained
        slack = OUTLIER_SLACK_MPS if self.velocity is not None else HAND_SPEED_MPS
        if miss > self.outlier_m + slack * dt:
            self.rejected += 1
            if self.rejected < OUTLIER_RUN_ACCEPTED:
                return False
            self.recent.clear()
        self.rejected = 0
        self._push(t, position)
        return True

    def _push(self, t: float, position: np.ndarray) -> None:
        recent = self.recent
        recent.append((float(t), float(position[0]), float(position[1]), float(position[2])))
        horizon = t - self.window_s
        while len(recent) > 2 and recent[0][0] < horizon:
            recent.popleft()
        self.velocity = _least_squares_velocity(recent)


def _least_squares_velocity(
    recent: deque[tuple[float, float, float, float]],
) -> tuple[float, float, float] | None:
    """Slope of the least-squares line through the recent samples, per axis.

    One pass of plain float sums: this runs on every sample, over a handful of points.
    """
    n = len(recent)
    if n < 2:
        return None
    t_ref = recent[-1][0]
    st = stt = sx = sy = sz = stx = sty = stz = 0.0
    for t, x, y, z in recent:
        t -= t_ref
        st += t
        stt += t * t
        sx += x
        sy += y
        sz += z
        stx += t * x
        sty += t * y
        stz += t * z
    denominator = n * stt - st * st
    if denominator <= 0.0:
        return None
    return (
        (n * stx - st * sx) / denominator,
        (n * sty - st * sy) / denominator,
        (n * stz - st * sz) / denominator,
    )


def clean_demonstration(
    times: np.ndarray,
    positions: np.ndarray,
    *,
    points: int,
    window_s: float,
    outlier_m: float,
) -> np.ndarray | None:
    """A completed reach as ``points`` evenly timed, smoothed positions, outliers removed.

    None when fewer than two usable samples remain.
    """
    times = np.asarray(times, dtype=float)
    positions = np.asarray(positions, dtype=float)
    finite = np.all(np.isfinite(positions), axis=1) & np.isfinite(times)
    times, positions = times[finite], positions[finite]
    if times.shape[0] < 2:
        return None
    gate = MotionFilter(times[0], positions[0], window_s=window_s, outlier_m=outlier_m)
    keep = np.ones(times.shape[0], dtype=bool)
    for i in range(1, times.shape[0]):
        keep[i] = gate.accept(times[i], positions[i])
    times, positions = times[keep], positions[keep]
    if times.shape[0] < 2 or times[-1] <= times[0]:
        return None
    grid = np.linspace(times[0], times[-1], points)
    smoothed = _smooth_onto(grid, times, positions)
    # keep the true end points: the reach starts and ends where the areas are
    smoothed[0], smoothed[-1] = positions[0], positions[-1]
    return smoothed


SMOOTHING_UNDERFLOW = 1e-300
"""A grid point whose kernel weights sum below this has no sample within ~1.9 s."""


def _smooth_onto(grid: np.ndarray, times: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Gaussian-kernel average (σ = DEMO_SMOOTHING_S) of ``positions`` at each ``grid`` time.

    A grid point inside a long run of lost samples (more than ~3.8 s between two
    samples) is so far from every sample that all its weights underflow to zero and the
    plain normalisation is 0/0. Those rows are normalised in log space instead (weights
    relative to the nearest sample), which gives the nearest samples' average there and
    the same values as before everywhere else.
    """
    log_w = -0.5 * ((grid[:, None] - times[None, :]) / DEMO_SMOOTHING_S) ** 2
    weights = np.exp(log_w)
    sums = weights.sum(axis=1, keepdims=True)
    starved = sums[:, 0] < SMOOTHING_UNDERFLOW
    if np.any(starved):
        stable = np.exp(log_w[starved] - log_w[starved].max(axis=1, keepdims=True))
        weights[starved] = stable
        sums[starved] = stable.sum(axis=1, keepdims=True)
    return (weights / sums) @ positions


@dataclass(frozen=True, eq=False)
class _ClassArrays:
    """What one fitted class contributes to :class:`_Candidates`, derived once per
    :class:`MotionClass` object (a refit installs a new one; a class is never changed)."""

    motion: MotionClass
    precisions: np.ndarray
    """(K, 3, 3) Cholesky factors of the precisions."""
    means: np.ndarray
    """(K, 3)."""
    constants: np.ndarray
    """(K,) log w_k + log|P_k| - 3/2 log 2π."""
    progress: np.ndarray
    """(K,) where along the class's mean path each component sits, 0 .. 1."""
    start: np.ndarray
    """(3,) where the mean path starts (feature space)."""

    @classmethod
    def of(cls, motion: MotionClass, path: np.ndarray) -> _ClassArrays:
        """``path``: the mean of the class's demonstrations, in feature space."""
        m = motion.mixture
        nearest = np.argmin(((m.means[:, None, :] - path[None]) ** 2).sum(axis=2), axis=1)
        return cls(
            motion=motion,
            precisions=m.precisions_cholesky,
            means=m.means,
            constants=m.component_constants(),
            progress=nearest / max(1, path.shape[0] - 1),
            start=path[0],
        )


@dataclass(frozen=True, eq=False)
class _Candidates:
    """Per-origin arrays, rebuilt only when a class from the origin is (re)fitted."""

    targets: list[str]
    centres_xy: np.ndarray
    """(T, 2) horizontal centres of the candidate areas."""
    class_target: np.ndarray
    """(C,) index into ``targets`` of each class's destination."""
    learnt_target: np.ndarray
    """(T,) bool: a learnt class ends there (False: novel, heading evidence only)."""
    single_class_targets: np.ndarray | None
    """When each learnt target has exactly one class (the origin is known): the class
    index of each learnt target, in target order; None otherwise."""
    precisions: np.ndarray
    """(C, K, 3, 3) Cholesky factors of the precisions, padded with zeros."""
    flat_precisions: np.ndarray
    """(3, C·K·3): the same, laid out so one matrix product maps x to every x·P_k."""
    means: np.ndarray
    """(C, K, 3) component means (feature space)."""
    progress: np.ndarray
    """(C, K): how far along its class's path each component sits, 0 (start) .. 1 (end)."""
    starts: np.ndarray
    """(C, 3): where the class's reaches started (feature space), mean over its history."""
    constants: np.ndarray
    """(C, K): log w_k + log|P_k| - 3/2 log 2π; -inf for padding."""
    shape: ReachShape | None = None
    """The reach shape pooled over every class (``shape_weight`` > 0 only)."""

    @classmethod
    def assemble(
        cls,
        targets: list[str],
        centres_xy: np.ndarray,
        class_targets: list[str],
        learnt: list[str],
        classes: Sequence[_ClassArrays],
        shape: ReachShape | None,
    ) -> _Candidates:
        """The padded per-class arrays from each class's own (``classes``, whose
        destinations are ``class_targets``); ``learnt``: the targets a class ends at."""
        k_max = max((c.means.shape[0] for c in classes), default=1)
        n = len(classes)
        precisions = np.zeros((n, k_max, 3, 3))
        means = np.zeros((n, k_max, 3))
        progress = np.ones((n, k_max))
        starts = np.zeros((n, 3))
        constants = np.full((n, k_max), -np.inf)
        for i, c in enumerate(classes):
            k = c.means.shape[0]
            precisions[i, :k] = c.precisions
            means[i, :k] = c.means
            constants[i, :k] = c.constants
            starts[i] = c.start
            progress[i, :k] = c.progress
        index = {name: i for i, name in enumerate(targets)}
        single = None
        if len(set(class_targets)) == len(class_targets):
            single = np.array([class_targets.index(n) for n in learnt], dtype=int)
        return cls(
            targets=targets,
            centres_xy=centres_xy.reshape(len(targets), 2),
            class_target=np.array([index[t] for t in class_targets], dtype=int),
            learnt_target=np.array([n in learnt for n in targets], dtype=bool),
            single_class_targets=single,
            precisions=precisions,
            flat_precisions=np.ascontiguousarray(precisions.transpose(2, 0, 1, 3).reshape(3, -1)),
            means=means,
            progress=progress,
            starts=starts,
            constants=constants,
            shape=shape,
        )

    def anchored_means(self, start: np.ndarray, strength: float) -> np.ndarray:
        """μ_k·P_k with each class's path moved to start where this reach started.

        A component at progress s moves by (1 - s)·strength·(start - class start): the
        early part of a path follows the hand's actual start, the end stays at the target.
        """
        shift = (start[None, :] - self.starts)[:, None, :] * (
            strength * (1.0 - self.progress)
        )[:, :, None]
        return np.einsum("ckd,ckde->cke", self.means + shift, self.precisions)

    def log_densities(self, x: np.ndarray, shifted_means: np.ndarray) -> np.ndarray:
        """log p_c(x) for every candidate class, (C,), given ``anchored_means``."""
        y = (x @ self.flat_precisions).reshape(shifted_means.shape) - shifted_means
        per_component = self.constants - 0.5 * (y * y).sum(axis=2)
        top = per_component.max(axis=1)
        return top + np.log(np.exp(per_component - top[:, None]).sum(axis=1))


class FusedPredictor(Predictor):
    type_name = "fused"
    description = (
        "Origin-filtered, per-sample mixture evidence fused with heading evidence, a margin "
        "with hysteresis, online adaptation (docs/prediction.md)."
    )
    Settings = FusedSettings
    settings: FusedSettings
    feature_dims = 3
    """Positions only."""

    def __init__(
        self,
        library: MotionLibrary,
        areas: Mapping[str, Area],
        options: Mapping[str, Any],
        *,
        seed: int = 0,
        learning: bool = True,
    ) -> None:
        super().__init__(library, areas, options, seed=seed, learning=learning)
        o = self.settings
        self._rate = o.reference_rate_hz
        self._cache: dict[str | None, tuple[list[MotionClass], _Candidates]] = {}
        """origin -> (the classes its candidates were built from, the candidates)."""
        self._class_arrays: dict[tuple[str, str], _ClassArrays] = {}
        """Each class's share of the candidates, for the MotionClass it names."""
        self._pending: dict[tuple[str, str], list[np.ndarray]] = {}
        self._shape_pool = ShapePool()
        self._planned: dict[tuple[str, str], tuple[list[np.ndarray], int]] = {}
        """(demonstrations, reaches) of every class planned since the library was loaded:
        ahead of the library while a fit is still running."""
        self._active = False
        self._decision = UNDECIDED
        self._transitions: dict[str, dict[str, float]] = {}
        """origin -> target -> completed motions seen, faded (the transition prior)."""

    # ------------------------------------------------------------------ reach

    @property
    def departure_m(self) -> float | None:
        depart = self.settings.depart_m
        return depart if depart > 0.0 else None

    @property
    def min_distance_scale(self) -> float:
        return self.settings.min_distance_scale

    @property
    def departure_onset(self) -> bool:
        return self.settings.depart_onset

    def begin_reach(self, origin: str | None, t: float, position: np.ndarray) -> None:
        self._active = True
        self._origin = origin
        self._cand = self._candidates(origin)
        n_classes = self._cand.class_target.shape[0]
        n_targets = len(self._cand.targets)
        self._gmm = np.zeros(n_classes)
        self._novel = np.zeros(n_targets)
        self._heading = np.zeros(n_targets)
        self._shape = np.zeros(n_targets)
        self._prior = self._transition_prior(origin, self._cand.targets)
        self._prior_odds = np.exp(self._prior) if self._prior is not None else None
        start = np.asarray(position, dtype=float)
        self._shape_scorer = (
            ShapeScorer(self._cand.shape, start, self._cand.centres_xy, self.settings.jitter_m)
            if self._cand.shape is not None
            else None
        )
        self._start_xy = start[:2].copy()
        self._chords = self._cand.centres_xy - self._start_xy
        self._filter = MotionFilter(
            t, start, window_s=self.settings.heading_window_s, outlier_m=self.settings.outlier_m
        )
        self._state = HandState(
            jitter_m=self.settings.state_jitter_m, jerk_mps3=self.settings.state_jerk_mps3
        )
        self._state.start(t, start)
        self._shifted_means = self._cand.anchored_means(
            self._features(start), self.settings.anchor_start
        )
        self._decision = UNDECIDED

    def end_reach(self) -> None:
        self._active = False
        self._decision = UNDECIDED

    def update(self, t: float, position: np.ndarray, window: SampleWindow) -> Decision:
        if not self._active:
            self.begin_reach(None, t, position)
        cand = self._cand
        if not cand.targets:
            return UNDECIDED
        x = np.asarray(position, dtype=float)
        if not (math.isfinite(x[0]) and math.isfinite(x[1]) and math.isfinite(x[2])):
            return self._decision
        o = self.settings
        last_t = self._filter.last[0]
        if not self._filter.accept(float(t), x):
            return self._decision
        dt = float(t) - last_t
        decay = 0.5 ** (dt / o.half_life_s)
        self._state.update(float(t), x)
        v3 = self._filter.velocity
        if o.heading_velocity == "kalman" and v3 is not None:
            v3 = self._state.velocity_tuple
        velocity = (v3[0], v3[1]) if v3 is not None else None
        speed = math.hypot(*velocity) if velocity is not None else 0.0
        if o.evidence_step_m > 0.0:
            # evidence per distance moved: a hand lingering near the origin proves nothing
            speed_3d = math.hypot(speed, v3[2]) if v3 is not None else 0.0
            weight = min(speed_3d * dt / o.evidence_step_m, MAX_SAMPLE_WEIGHT)
        else:
            weight = min(dt * self._rate, MAX_SAMPLE_WEIGHT)

        if self._gmm.shape[0] and weight > 0.0:
            log_p = cand.log_densities(self._features(x), self._shifted_means)
            top = float(log_p.max())
            if o.novel_targets:
                top = max(top, o.novel_log_density)
                novel = max(o.novel_log_density - top, -o.gmm_cap)
                self._novel = self._novel * decay + o.gmm_weight * weight * novel
            deficit = np.maximum(log_p - top, -o.gmm_cap)
            self._gmm = self._gmm * decay + o.gmm_weight * weight * deficit
        else:
            self._gmm *= decay
            self._novel *= decay
        self._shape *= decay
        if self._shape_scorer is not None and weight > 0.0:
            log_s = self._shape_scorer(x)
            top, floor, scale = max(log_s), -o.gmm_cap, o.shape_weight * weight
            self._shape += [scale * max(v - top, floor) for v in log_s]
        self._heading *= decay
        if velocity is not None and speed >= o.min_speed_mps and speed > 0.0:
            cos = self._heading_cosines(x[:2], velocity, speed)
            self._heading += o.heading_weight * weight * (cos - 1.0)

        total = self._heading + self._shape
        if cand.single_class_targets is not None:
            total[cand.learnt_target] += self._gmm[cand.single_class_targets]
        else:
            gmm_by_target = np.full(len(cand.targets), -np.inf)
            np.maximum.at(gmm_by_target, cand.class_target, self._gmm)
            total[cand.learnt_target] += gmm_by_target[cand.learnt_target]
        if o.novel_targets:
            novel = ~cand.learnt_target
            total[novel] += self._novel[novel]
        prior = self._prior
        if prior is not None and o.prior_decides:
            total += prior
            prior = None
        probs = probabilities(total)
        calibrated = None
        if prior is not None or o.temperature != 1.0:
            # softmax((e + prior) / T) without a second softmax: p·exp(prior), ^(1/T)
            calibrated = probs * self._prior_odds if prior is not None else probs
            if o.temperature != 1.0:
                calibrated = calibrated ** (1.0 / o.temperature)
            calibrated = calibrated / calibrated.sum()
        self._decision = self._decide(probs, calibrated)
        return self._decision

    def _transition_prior(self, origin: str | None, targets: list[str]) -> np.ndarray | None:
        """Log prior per candidate from what followed ``origin`` before, or None (off).

        Dirichlet-smoothed frequencies (one pseudo-count per candidate, so a first
        reach is flat), weighted by ``prior_weight`` and floored at ``prior_cap`` below
        the most likely candidate: with the cap below the margin's log-odds the prior
        alone names nothing, and a wrong prior costs at most ``prior_cap`` nats of
        evidence before the right call.
        """
        weight = self.settings.prior_weight
        if weight <= 0.0 or origin is None or len(targets) < 2:
            return None
        seen = self._transitions.get(origin, {})
        log_p = weight * np.log(np.array([seen.get(t, 0) + 1.0 for t in targets]))
        return np.maximum(log_p - log_p.max(), -self.settings.prior_cap)

    def _count_transition(self, origin: str, target: str) -> None:
        """One completed motion: the operator went from ``origin`` to ``target``.

        Earlier motions from the origin fade by PRIOR_FORGET each time, so a prior that
        has become wrong (the operator changed habit) is outvoted within a few reaches
        instead of after as many as built it."""
        seen = self._transitions.setdefault(origin, {})
        for name in seen:
            seen[name] *= PRIOR_FORGET
        seen[target] = seen.get(target, 0.0) + 1.0

    def _heading_cosines(
        self, xy: np.ndarray, velocity: tuple[float, float], speed: float
    ) -> np.ndarray:
        """cos θ between the velocity and the direction the hand should move in now if it
        were going to each candidate area.

        With ``heading_arc`` that direction is the tangent at the hand of the circle
        through the reach's start, the hand and the area's centre (tangent-chord angle):
        reaches bow, and on a bowed path the hand heads neither straight at the target
        nor along the start-target chord. Without it, it is the straight direction from
        ``heading_anchor`` (a point between the start and the hand) to the area.
        """
        o = self.settings
        to_target = self._cand.centres_xy - xy
        tx, ty = to_target[:, 0], to_target[:, 1]
        vx, vy = velocity
        along = tx * vx + ty * vy  # |t||v| cos
        across = tx * vy - ty * vx  # |t||v| sin (v relative to t)
        dist = np.sqrt(tx * tx + ty * ty)
        if o.heading_arc:
            # signed angle from the chord (start->area) to start->hand, faded in over the
            # first few centimetres where the start->hand direction is mostly jitter;
            # the expected direction is to_target rotated by that angle
            fx, fy = float(xy[0] - self._start_xy[0]), float(xy[1] - self._start_xy[1])
            chord = self._chords
            cross = chord[:, 0] * fy - chord[:, 1] * fx
            dot = chord[:, 0] * fx + chord[:, 1] * fy
            angle = np.arctan2(cross, dot) * min(1.0, math.hypot(fx, fy) / ARC_FADE_M)
            return (np.cos(angle) * along + np.sin(angle) * across) / (
                np.maximum(dist, 1e-6) * speed
            )
        anchor = self._start_xy + o.heading_anchor * (xy - self._start_xy)
        d = self._cand.centres_xy - anchor
        dist = np.sqrt((d * d).sum(axis=1))
        return (d @ np.asarray(velocity)) / (np.maximum(dist, 1e-6) * speed)

    def _decide(self, probs: np.ndarray, calibrated: np.ndarray | None = None) -> Decision:
        """Margin with hysteresis over the candidate areas' probabilities ``probs``;
        ``calibrated`` (None: the same) are what the decision reports as its
        ``probabilities``, for a dispatcher's threshold."""
        targets = self._cand.targets
        scores = {name: float(p) for name, p in zip(targets, probs, strict=True)}
        reported = scores
        if calibrated is not None:
            reported = {name: float(p) for name, p in zip(targets, calibrated, strict=True)}
        best = int(np.argmax(probs))
        current = self._decision.target
        if probs[best] >= self.settings.margin:
            target: str | None = targets[best]
        elif current is not None and scores.get(current, 0.0) >= self.settings.release:
            target = current
        else:
            target = None
        if target is None:
            return Decision(None, scores, probabilities=reported)
        area = self.areas[target]
        eta = self._state.time_to_reach(area.center, area.radius)
        return Decision(target, scores, eta, reported)

    def _features(self, positions: np.ndarray) -> np.ndarray:
        """Positions as the mixtures see them: height scaled by ``height_scale``, because
        how high the hand lifts varies from reach to reach more than where it goes."""
        scale = self.settings.height_scale
        if scale == 1.0:
            return positions
        out = np.array(positions, dtype=float)
        out[..., 2] *= scale
        return out

    # ------------------------------------------------------------------ candidates

    def _candidates(self, origin: str | None) -> _Candidates:
        """The origin's candidates, rebuilt when one of its classes was (re)fitted.

        A reach starts after nearly every completed reach on a busy session, and each
        may have installed a fit or planned one (which changes the pooled shape), so
        nothing here is rebuilt from scratch: a class's arrays are derived once per
        fitted class (:class:`_ClassArrays`), an origin's candidates are reassembled
        from them only when one of its classes changed, and the shape is re-pooled from
        per-class blocks (:class:`ShapePool`). Measured on the busy six-area session,
        rebuilding everything took 0.7 ms per reach idle and 2-8 ms beside the fits.
        """
        classes = self.library.from_origin(origin)
        shape = self._reach_shape() if self.settings.shape_weight > 0.0 else None
        cached = self._cache.get(origin)
        if cached is not None and _same_objects(cached[0], classes):
            cand = cached[1]
            if cand.shape is not shape:
                cand = dataclasses.replace(cand, shape=shape)
                self._cache[origin] = (classes, cand)
            return cand
        learnt = [name for name in self.areas if any(c.target == name for c in classes)]
        targets = list(learnt)
        if self.settings.novel_targets:
            targets += [n for n in self.areas if n != origin and n not in learnt]
        cand = _Candidates.assemble(
            targets,
            np.array([self.areas[n].center[:2] for n in targets], dtype=float),
            [c.target for c in classes],
            learnt,
            [self._arrays_of(c) for c in classes],
            shape,
        )
        self._cache[origin] = (classes, cand)
        return cand

    def _arrays_of(self, motion: MotionClass) -> _ClassArrays:
        """``motion``'s share of the candidates, derived once per fitted class."""
        known = self._class_arrays.get(motion.key)
        if known is not None and known.motion is motion:
            return known
        path = self._features(np.mean(motion.demonstrations, axis=0))
        arrays = _ClassArrays.of(motion, path)
        self._class_arrays[motion.key] = arrays
        return arrays

    def _reach_shape(self) -> ReachShape:
        """The reach shape pooled over every class's kept reaches, as planned.

        It reads the reaches each class keeps (known when a motion is planned, before its
        fit is installed), never the mixtures, so a reach from one area need not wait for
        another area's fits (:meth:`library_scope`); in the order the classes were first
        learnt, which is the library's. Re-pooled only when a class's kept reaches
        changed, from per-class blocks of each reach's :class:`PathStats`, computed once
        per reach (:class:`ShapePool`): rebuilding it from the paths took 13 ms at the
        start of a reach after every change on a busy session."""
        reaches = {c.key: c.demonstrations for c in self.library}
        reaches.update((key, demos) for key, (demos, _) in self._planned.items())
        return self._shape_pool.shape(
            (key, demos, self.areas[key[1]].center) for key, demos in reaches.items()
        )

    def library_scope(self, origin: str | None) -> str | None:
        """A reach reads the mixtures of its origin's classes only (the pooled shape
        reads planned reaches): a replay waits only for those fits when it begins."""
        return origin

    # ------------------------------------------------------------------ learning

    def learn(self, origin: str, target: str, times: np.ndarray, positions: np.ndarray) -> bool:
        return learn_now(self, origin, target, times, positions)

    def learning_job(
        self, origin: str, target: str, times: np.ndarray, positions: np.ndarray
    ) -> LearningJob:
        """Plan here (clean the reach, queue it, decide whether the class is due for a
        fit); RTG and the fit are the job's ``fit``, which the run calls beside the
        sample path. What the class holds is tracked in ``_planned`` from this moment, so
        a reach that completes before an earlier fit is installed still builds on it."""
        nothing = LearningJob(origin, target, new_class=False)
        if not self.learning:
            return nothing
        self._count_transition(origin, target)
        key = (origin, target)
        known = self._planned.get(key)
        if known is None and (stored := self.library.get(origin, target)) is not None:
            known = (stored.demonstrations, stored.reaches)
        if known is not None and not self.settings.adapt:
            return nothing
        o = self.settings
        demo = clean_demonstration(
            times,
            positions,
            points=o.resample_points,
            window_s=o.heading_window_s,
            outlier_m=o.outlier_m,
        )
        if demo is None:
            return nothing
        if known is None:
            demos, reaches = [demo], 1
        else:
            # Later reaches wait here until the class is due for a refit, so that a long
            # session does not spend a fit on every reach of a class that has settled.
            pending = self._pending.setdefault(key, [])
            pending.append(demo)
            reaches = known[1] + len(pending)
            if not self._refit_due(reaches):
                return nothing
            demos = [*known[0], *pending]
            pending.clear()
        demos = demos[-o.history :]
        self._planned[key] = (demos, reaches)
        if o.shape_weight > 0.0:
            # re-pooled now, at the reach's end, so that the next reach's start (its
            # busiest sample) finds it ready; the same shape whenever it is pooled
            self._reach_shape()
        features = [self._features(d) for d in demos]
        installed = self.library.get(origin, target)
        fit = functools.partial(
            fit_fused_class,
            origin,
            target,
            demos,
            features,
            reaches,
            start=installed.mixture if installed is not None else None,
            seed=self.seed,
            trajectories=o.trajectories,
            delta=o.delta,
            components=o.components,
            jitter_m=o.jitter_m,
        )
        return LearningJob(origin, target, new_class=known is None, fit=fit)

    def _refit_due(self, reaches: int) -> bool:
        """Refit on each of a class's first ``history`` reaches, then every ``adapt_every``."""
        o = self.settings
        return reaches <= o.history or reaches % o.adapt_every == 0


def _same_objects(a: Sequence[object], b: Sequence[object]) -> bool:
    return len(a) == len(b) and all(x is y for x, y in zip(a, b, strict=True))


def fit_fused_class(
    origin: str,
    target: str,
    demos: list[np.ndarray],
    features: list[np.ndarray],
    reaches: int,
    *,
    start: Mixture | None,
    seed: int,
    trajectories: int,
    delta: float,
    components: int,
    jitter_m: float,
) -> MotionClass:
    """RTG and the mixture fit of one class: a pure function of arrays and plain values,
    so that the learner can run it in another process (``reachflow.fit_worker``)."""
    rng = class_rng(seed, origin, target, reaches)
    sets = rtg_points(features, trajectories, delta, rng, include_demonstrations=True)
    points = np.concatenate([s.reshape(-1, s.shape[-1]) for s in sets], axis=0)
    mixture = em_mixture(
        points,
        start=start,  # a refit starts from the class's model: a few iterations
        means_init=spread_along(features[-1], components),
        n_components=components,
        reg_covar=jitter_m**2,
    )
    return MotionClass(origin, target, mixture, demos, reaches)
