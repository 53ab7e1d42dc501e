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
- Kinematic evidence (``stop_weight``, prediction/kinematics.py): where the braking hand
  will stop under a minimum-jerk profile, against each candidate's centre; it tells a
  near area from a far one in the same direction, which position and heading cannot.
- An area is named only when its probability reaches ``margin``; it stays named until
  it falls below ``release`` (hysteresis); otherwise the decision is "undecided".
  No prediction is better than a wrong one.
- A transition prior (``prior_weight``), learnt online from the motions the operator
  completed (what usually follows this origin), adds capped log-odds to the calibrated
  ``probabilities`` a dispatcher thresholds (the base rate the evidence lacks); in the
  margin decision too (``prior_decides``, measured: the real right wrist in time on 79 %
  instead of 61 %, the synthetic sets within their seed noise).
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

from reachflow.continuity import GUESS_HORIZON_S
from reachflow.prediction.base import (
    UNDECIDED,
    Decision,
    LearningJob,
    Predictor,
    SampleWindow,
    learn_now,
)
from reachflow.prediction.gmm import Mixture, em_mixture, spread_along
from reachflow.prediction.handstate import HandState
from reachflow.prediction.kinematics import StopScorer
from reachflow.prediction.learning import class_rng, rtg_points
from reachflow.prediction.library import MotionClass, MotionLibrary
from reachflow.prediction.options import FusedSettings
from reachflow.prediction.shape import ReachShape, ShapePool, ShapeScorer
from reachflow.prediction.variation import OperatorVariation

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
FORGET_STEP_S = 0.1
"""Evidence fades by at most this much time per sample: across a dropout nothing new
was seen, so nothing is forgotten for it (a 0.6-s dropout at the end of a long reach
otherwise faded the mixtures' evidence to a fifth, and the transition prior alone
withdrew a right call 0.1 s before the hand arrived)."""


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
        x, y, z = (float(v) for v in position[:3])
        self._push(float(t), x, y, z)

    @property
    def last(self) -> tuple[float, float, float, float]:
        return self.recent[-1]

    def accept(self, t: float, x: float, y: float, z: float) -> bool:
        """Take the sample (x, y, z) at ``t`` unless it is an outlier; True when taken.

        Plain floats: this runs on every sample."""
        lt, lx, ly, lz = self.recent[-1]
        dt = t - lt
        if dt <= 0.0:
            return False
        v = self.velocity or (0.0, 0.0, 0.0)
        ahead = min(dt, GUESS_HORIZON_S)
        miss = math.dist((x, y, z), (lx + v[0] * ahead, ly + v[1] * ahead, lz + v[2] * ahead))
        # without a velocity yet (the reach's first samples) the hand may be anywhere a
        # fast reach takes it; once the velocity is known only its change is unexplained
        slack = OUTLIER_SLACK_MPS if self.velocity is not None else HAND_SPEED_MPS
        # beyond the guess's horizon the hand moved on unseen (a dropout)
        unseen = HAND_SPEED_MPS * max(0.0, dt - GUESS_HORIZON_S)
        if miss > self.outlier_m + slack * dt + unseen:
            self.rejected += 1
            if self.rejected < OUTLIER_RUN_ACCEPTED:
                return False
            self.recent.clear()
        self.rejected = 0
        self._push(t, x, y, z)
        return True

    def _push(self, t: float, x: float, y: float, z: float) -> None:
        recent = self.recent
        recent.append((t, x, y, z))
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
    for i, (t, (x, y, z)) in enumerate(zip(times.tolist(), positions.tolist(), strict=True)):
        if i:
            keep[i] = gate.accept(t, x, y, z)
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


def _quadratic_terms(precisions: np.ndarray) -> np.ndarray:
    """The part of :func:`_quadratic_form` a class fixes, whatever the reach: the
    coefficients of x², y², z², xy, xz, yz, from A_k = P_k P_kᵀ. ``precisions``
    (C, K, 3, 3) Cholesky factors (zeros for padding); returns (C, K, 6)."""
    a = np.einsum("ckij,cklj->ckil", precisions, precisions)
    return np.stack(
        [
            -0.5 * a[..., 0, 0],
            -0.5 * a[..., 1, 1],
            -0.5 * a[..., 2, 2],
            -a[..., 0, 1],
            -a[..., 0, 2],
            -a[..., 1, 2],
        ],
        axis=-1,
    )


def _quadratic_form(
    quadratic_terms: np.ndarray,
    precisions: np.ndarray,
    shifted_means: np.ndarray,
    constants: np.ndarray,
) -> np.ndarray:
    """Every component's log-density as a linear form in the sample's monomials.

    log N_k(x) = c_k - ½‖x·P_k - μ_k·P_k‖² expands to
    c_k - ½ xᵀA_k x + x·b_k - ½‖μ_k·P_k‖² with A_k = P_k P_kᵀ and b_k = P_k (μ_k·P_k)ᵀ,
    so with the monomials (x², y², z², xy, xz, yz, x, y, z, 1) of a sample one matrix
    product gives all C·K of them: the per-sample cost is one call, not a dozen.
    ``quadratic_terms`` (C, K, 6) from :func:`_quadratic_terms` (once per class set);
    ``precisions`` (C, K, 3, 3) Cholesky factors, ``shifted_means`` (C, K, 3) = μ_k·P_k
    (this reach's), ``constants`` (C, K) (-inf for padding, whose row is then -inf).
    Returns (C·K, 10).
    """
    b = np.einsum("ckij,ckj->cki", precisions, shifted_means)
    c = constants - 0.5 * (shifted_means * shifted_means).sum(axis=2)
    form = np.concatenate([quadratic_terms, b, c[..., None]], axis=-1)
    return np.ascontiguousarray(form.reshape(-1, 10))


def _arc_heading_cosine(
    tx: float,
    ty: float,
    chord_x: float,
    chord_y: float,
    fx: float,
    fy: float,
    fade: float,
    vx: float,
    vy: float,
) -> float:
    """cos θ between the unit velocity (vx, vy) and the tangent, at the hand, of the
    circle through the reach's start, the hand and an area's centre (tangent-chord
    angle): reaches bow, and on a bowed path the hand heads neither straight at the
    target nor along the start-target chord.

    (tx, ty) is hand -> area, (chord_x, chord_y) start -> area, (fx, fy) start -> hand.
    The expected direction is hand -> area rotated by the signed angle from the chord to
    start -> hand, faded in (``fade``) over the first few centimetres where the start ->
    hand direction is mostly jitter.
    """
    angle = math.atan2(chord_x * fy - chord_y * fx, chord_x * fx + chord_y * fy) * fade
    along = tx * vx + ty * vy
    across = tx * vy - ty * vx
    return (math.cos(angle) * along + math.sin(angle) * across) / max(
        math.sqrt(tx * tx + ty * ty), 1e-6
    )


def _straight_heading_cosine(dx: float, dy: float, vx: float, vy: float) -> float:
    """cos θ between the unit velocity and the straight direction (dx, dy) to an area
    (from ``heading_anchor``, a point between the start and the hand)."""
    return (dx * vx + dy * vy) / max(math.sqrt(dx * dx + dy * dy), 1e-6)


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
    classes_of_target: tuple[tuple[int, ...], ...]
    """Per target, the indices of the classes that end there (none: a novel target)."""
    precisions: np.ndarray
    """(C, K, 3, 3) Cholesky factors of the precisions, padded with zeros."""
    quadratic_terms: np.ndarray
    """(C, K, 6): what the precisions give every reach's :func:`_quadratic_form`."""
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
        classes: Sequence[_ClassArrays],
        shape: ReachShape | None,
    ) -> _Candidates:
        """The padded per-class arrays from each class's own (``classes``, whose
        destinations are ``class_targets``)."""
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
        return cls(
            targets=targets,
            centres_xy=centres_xy.reshape(len(targets), 2),
            class_target=np.array([index[t] for t in class_targets], dtype=int),
            classes_of_target=tuple(
                tuple(c for c, t in enumerate(class_targets) if t == name) for name in targets
            ),
            precisions=precisions,
            quadratic_terms=_quadratic_terms(precisions),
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
        self._variation = OperatorVariation()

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
        start = np.asarray(position, dtype=float)
        self._begin_evidence(origin, start)
        self._shape_scorer = (
            ShapeScorer(self._cand.shape, start, self._cand.centres_xy, self.settings.jitter_m)
            if self._cand.shape is not None
            else None
        )
        # kinematic evidence: where the braking hand will stop (prediction/kinematics.py)
        self._stop_scorer = (
            StopScorer(
                start,
                self._cand.centres_xy,
                [self.areas[n].radius for n in self._cand.targets],
                jitter_m=self.settings.state_jitter_m,
                jerk_mps3=self.settings.state_jerk_mps3,
            )
            if self.settings.stop_weight > 0.0
            else None
        )
        self._filter = MotionFilter(
            t, start, window_s=self.settings.heading_window_s, outlier_m=self.settings.outlier_m
        )
        self._state = HandState(
            jitter_m=self.settings.state_jitter_m,
            jerk_mps3=self.settings.state_jerk_mps3,
            track_onset=False,  # the tracker detects onsets (departure_onset), not this
        )
        self._state.start(t, start)
        self._decision = UNDECIDED

    def _begin_evidence(self, origin: str | None, start: np.ndarray) -> None:
        """Zero the evidence and lay out what every sample of this reach reads.

        The mixtures' densities stay arrays (classes × components can be hundreds):
        one matrix product per sample (:func:`_quadratic_form`). The evidence per class
        and per candidate area is plain floats, because a reach has a handful of
        candidates and a dozen numpy calls on arrays that short cost more than a loop
        (measured: 115 µs a sample with arrays, 45 µs with floats; docs/prediction.md).
        """
        cand = self._cand
        self._gmm = [0.0] * cand.class_target.shape[0]
        """Per candidate class: its mixture's evidence."""
        self._novel = 0.0
        self._other = [0.0] * len(cand.targets)
        """Per candidate area: heading, reach-shape and kinematic evidence (they fade
        alike)."""
        prior = self._transition_prior(origin, cand.targets)
        self._prior_odds = np.exp(prior).tolist() if prior is not None else None
        self._prior = prior.tolist() if prior is not None else None
        self._belief = self._belief_log_odds(cand.targets)
        self._quadratic = _quadratic_form(
            cand.quadratic_terms,
            cand.precisions,
            cand.anchored_means(self._features(start), self.settings.anchor_start),
            cand.constants,
        )
        sx, sy = float(start[0]), float(start[1])
        self._start_xy = (sx, sy)
        self._rows = [
            (cx, cy, cx - sx, cy - sy, classes)
            for (cx, cy), classes in zip(
                cand.centres_xy.tolist(), cand.classes_of_target, strict=True
            )
        ]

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
        px, py, pz = x.tolist()[:3]
        if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)):
            return self._decision
        o = self.settings
        t = float(t)
        last_t = self._filter.last[0]
        if not self._filter.accept(t, px, py, pz):
            return self._decision
        dt = t - last_t
        decay = 0.5 ** (min(dt, FORGET_STEP_S) / o.half_life_s)
        point = (px, py, pz)
        self._state.update(t, point)
        v3 = self._filter.velocity
        if o.heading_velocity == "kalman" and v3 is not None:
            v3 = self._state.velocity_tuple
        speed = math.hypot(v3[0], v3[1]) if v3 is not None else 0.0
        if o.evidence_step_m > 0.0:
            # evidence per distance moved: a hand lingering near the origin proves nothing
            speed_3d = math.hypot(speed, v3[2]) if v3 is not None else 0.0
            weight = min(speed_3d * dt / o.evidence_step_m, MAX_SAMPLE_WEIGHT)
        else:
            weight = min(dt * self._rate, MAX_SAMPLE_WEIGHT)

        gmm = self._accumulate_mixtures(px, py, pz, decay, weight)
        log_s = None
        if self._shape_scorer is not None and weight > 0.0:
            log_s = self._shape_scorer(px, py, pz)
            shape_top, shape_scale = max(log_s), o.shape_weight * weight
        stop = None
        if self._stop_scorer is not None:
            stop = self._stop_scorer(t, point, window, o.gmm_cap)
            if stop is not None and weight > 0.0:
                stop_scale = o.stop_weight * weight
            else:
                stop = None
        heading = v3 is not None and speed >= o.min_speed_mps and speed > 0.0
        if heading:
            heading_scale = o.heading_weight * weight
            vx, vy = v3[0] / speed, v3[1] / speed
            sx, sy = self._start_xy
            fx, fy = px - sx, py - sy
            fade = min(1.0, math.hypot(fx, fy) / ARC_FADE_M)
            anchor = o.heading_anchor
            ax, ay = sx + anchor * fx, sy + anchor * fy
        floor, other, novel = -o.gmm_cap, self._other, self._novel
        arc, novel_targets = o.heading_arc, o.novel_targets
        total = []
        for i, (cx, cy, chord_x, chord_y, classes) in enumerate(self._rows):
            e = other[i] * decay
            if log_s is not None:
                e += shape_scale * max(log_s[i] - shape_top, floor)
            if stop is not None:
                e += stop_scale * stop[i]
            if heading:
                cos = (
                    _arc_heading_cosine(cx - px, cy - py, chord_x, chord_y, fx, fy, fade, vx, vy)
                    if arc
                    else _straight_heading_cosine(cx - ax, cy - ay, vx, vy)
                )
                e += heading_scale * cos - heading_scale
            other[i] = e
            # a target's mixture evidence is its best class's (several only when the
            # origin is unknown); a target no class ends at has the novel evidence
            if len(classes) == 1:
                e += gmm[classes[0]]
            elif classes:
                e += max(map(gmm.__getitem__, classes))
            elif novel_targets:
                e += novel
            total.append(e)
        self._decision = self._decide(*self._probabilities(total))
        return self._decision

    def _accumulate_mixtures(
        self, px: float, py: float, pz: float, decay: float, weight: float
    ) -> list[float]:
        """Fade every candidate class's mixture evidence and add this sample's capped
        log-likelihood deficit (and the novel targets' flat density's); returns the
        classes' evidence. One matrix product gives every component's log-density."""
        o = self.settings
        self._novel *= decay
        if not (self._gmm and weight > 0.0):
            self._gmm = [g * decay for g in self._gmm]
            return self._gmm
        fz = pz * o.height_scale
        monomials = np.array(
            [px * px, py * py, fz * fz, px * py, px * fz, py * fz, px, py, fz, 1.0]
        )
        per_component = (self._quadratic @ monomials).reshape(self._cand.constants.shape)
        log_p = np.logaddexp.reduce(per_component, axis=1).tolist()
        top = max(log_p)
        scale, floor = o.gmm_weight * weight, -o.gmm_cap
        if o.novel_targets:
            top = max(top, o.novel_log_density)
            self._novel += scale * max(o.novel_log_density - top, floor)
        self._gmm = [
            g * decay + scale * max(v - top, floor) for g, v in zip(self._gmm, log_p, strict=True)
        ]
        return self._gmm

    def _probabilities(self, total: list[float]) -> tuple[list[float], list[float]]:
        """The candidates' probabilities (softmax of the evidence ``total`` and the task's
        belief) and the calibrated ones a dispatcher thresholds: with the transition
        prior's odds, and sharpened or flattened by ``temperature``; the same list when
        neither applies."""
        o = self.settings
        if self._belief is not None:
            total = [e + b for e, b in zip(total, self._belief, strict=True)]
        prior_odds = self._prior_odds
        if prior_odds is not None and o.prior_decides:
            total = [e + p for e, p in zip(total, self._prior, strict=True)]
            prior_odds = None
        top = max(total)
        weights = [math.exp(e - top) for e in total]
        norm = sum(weights)
        probs = [w / norm for w in weights]
        calibrated = probs
        if prior_odds is not None:
            # softmax(e + prior) is exp(e)·exp(prior), normalised: the same exponentials
            calibrated = [w * odds for w, odds in zip(weights, prior_odds, strict=True)]
        if o.temperature != 1.0:
            calibrated = [p ** (1.0 / o.temperature) for p in calibrated]
        if calibrated is not probs:
            norm = sum(calibrated)
            calibrated = [p / norm for p in calibrated]
        return probs, calibrated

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

    def _belief_log_odds(self, targets: list[str]) -> list[float] | None:
        """Log-odds per candidate from the task supervisor's belief, or None (no belief,
        ``belief_cap`` 0, or it expects every candidate alike).

        An area's weight w in [0, 1] gives max(log w, -``belief_cap``): an expected area
        loses nothing, one the task does not expect at most ``belief_cap`` nats, which
        the hand's own evidence overturns within a few samples when the belief is wrong
        (a product moved by hand, a slot checked)."""
        cap = self.settings.belief_cap
        if self.belief is None or cap <= 0.0 or len(targets) < 2:
            return None
        weights = self.belief.target_weights()
        floor = math.exp(-cap)
        log_odds = []
        for target in targets:
            w = min(float(weights.get(target, 1.0)), 1.0)
            log_odds.append(math.log(w) if w > floor else -cap)  # also NaN, negative
        return log_odds if min(log_odds) < 0.0 else None

    def _count_transition(self, origin: str, target: str) -> None:
        """One completed motion: the operator went from ``origin`` to ``target``.

        Earlier motions from the origin fade by PRIOR_FORGET each time, so a prior that
        has become wrong (the operator changed habit) is outvoted within a few reaches
        instead of after as many as built it."""
        seen = self._transitions.setdefault(origin, {})
        for name in seen:
            seen[name] *= PRIOR_FORGET
        seen[target] = seen.get(target, 0.0) + 1.0

    def _decide(self, probs: list[float], calibrated: list[float]) -> Decision:
        """Margin with hysteresis over the candidate areas' probabilities ``probs``;
        ``calibrated`` are what the decision reports as its ``probabilities``, for a
        dispatcher's threshold (the same list when nothing calibrates them)."""
        targets = self._cand.targets
        scores = dict(zip(targets, probs, strict=True))
        reported = scores if calibrated is probs else dict(zip(targets, calibrated, strict=True))
        best = probs.index(max(probs))
        current = self._decision.target
        if probs[best] >= self.settings.margin:
            target: str | None = targets[best]
        elif current is not None and scores.get(current, 0.0) >= self.settings.release:
            target = current
        else:
            target = None
        if target is None:
            return Decision(None, scores, probabilities=reported)
        return Decision(target, scores, self.eta_to(target), reported)

    def eta_to(self, area: str) -> float | None:
        if not self._active or area not in self.areas:
            return None
        a = self.areas[area]
        return self._state.time_to_reach(a.center, a.radius)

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
        if known is not None:
            # compared with the class's latest reach: waiting for a refit, or planned
            waiting = self._pending.get(key)
            self._variation.observe(demo, waiting[-1] if waiting else known[0][-1])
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
            jitter_m=self._variation.blur_m(
                demos[-1],
                per_deviation=o.blur_per_deviation,
                floor_m=o.blur_floor_m,
                prior_m=o.jitter_m,
            ),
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
