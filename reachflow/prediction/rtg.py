"""Random trajectory generation (RTG), exactly as thesis 4.3.1 describes it.

One demonstration X (L×D) is expanded into many smooth variants, so a Gaussian mixture
can be fitted to a single example. The perturbation δX is drawn from N(0, R⁻¹) with
R = AᵀA, A the second-order finite-difference matrix: the inverse of a smoothness
penalty, so the noise is smooth and vanishes towards the ends. While the variant is
further than Δ from X by DTW, δX is shrunk by Q (R⁻¹ with each column scaled so its
largest element is 1/L), which smooths and shrinks it at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from reachflow.prediction.dtw import dtw_from_costs, dtw_lower_bound, pairwise_distances

MAX_SHRINK_STEPS = 200
"""Q contracts every column by a bounded factor; this only guards against Δ = 0."""


def second_difference_matrix(length: int) -> np.ndarray:
    """A, the (L+2)×L second-order finite-difference matrix: column j is 1, -2, 1 at rows j..j+2."""
    if length < 1:
        raise ValueError("a trajectory needs at least one sample")
    a = np.zeros((length + 2, length))
    for j in range(length):
        a[j, j] = 1.0
        a[j + 1, j] = -2.0
        a[j + 2, j] = 1.0
    return a


@dataclass(frozen=True)
class RtgMatrices:
    """The matrices RTG needs for one trajectory length, computed once per length."""

    covariance: np.ndarray
    """R⁻¹ = (AᵀA)⁻¹."""
    covariance_factor: np.ndarray
    """Lower Cholesky factor of R⁻¹, to draw from N(0, R⁻¹)."""
    shrink: np.ndarray
    """Q: R⁻¹ with each column scaled so that its largest element is 1/L."""


@lru_cache(maxsize=64)
def rtg_matrices(length: int) -> RtgMatrices:
    """R⁻¹, its Cholesky factor and Q for trajectories of ``length`` samples (cached)."""
    a = second_difference_matrix(length)
    covariance = np.linalg.inv(a.T @ a)
    covariance = 0.5 * (covariance + covariance.T)
    factor = np.linalg.cholesky(covariance)
    shrink = covariance / (covariance.max(axis=0, keepdims=True) * length)
    for m in (covariance, factor, shrink):
        m.setflags(write=False)
    return RtgMatrices(covariance, factor, shrink)


def generate_trajectories(
    demonstration: np.ndarray, count: int, delta: float, rng: np.random.Generator
) -> np.ndarray:
    """``count`` RTG variants of ``demonstration`` (L, D), each within DTW ``delta`` of it.

    Returns (count, L, D). For each variant: δX with columns ~ N(0, R⁻¹); while
    DTW(X, X + δX) > Δ: δX ← Q·δX. All variants are processed together; the exact DTW
    is computed only once a cheap lower bound no longer proves the variant too far.
    """
    x = np.asarray(demonstration, dtype=float)
    if x.ndim != 2 or x.shape[0] < 1:
        raise ValueError("a demonstration must have shape (L, D) with L >= 1")
    return generate_for_each(x[None], count, delta, rng)[0]


def generate_for_each(
    demonstrations: np.ndarray, count: int, delta: float, rng: np.random.Generator
) -> np.ndarray:
    """``count`` RTG variants of each of ``demonstrations`` (B, L, D) -> (B, count, L, D).

    The same variants as :func:`generate_trajectories` called on each demonstration in
    turn with the same generator (the noise is drawn in the same order, and every
    variant is shrunk on its own), but one batch through the DTW loop instead of B:
    refitting a class from its five kept reaches costs one pass, not five.
    """
    x = np.asarray(demonstrations, dtype=float)
    if x.ndim != 3 or x.shape[1] < 1:
        raise ValueError("demonstrations must have shape (B, L, D) with L >= 1")
    n_demos, length, dims = x.shape
    if count < 1:
        return np.empty((n_demos, 0, length, dims))
    m = rtg_matrices(length)
    # columns θ_i ~ N(0, R⁻¹): R⁻¹ = F Fᵀ, so F·z with z ~ N(0, I) per column
    noise = rng.standard_normal((n_demos * count, length, dims))
    delta_x = m.covariance_factor @ noise  # one batched product (einsum: 10x slower)
    reference = np.repeat(x, count, axis=0)
    active = np.arange(n_demos * count)
    for _ in range(MAX_SHRINK_STEPS + 1):
        ref = reference[active]
        costs = pairwise_distances(ref, ref + delta_x[active])
        too_far = dtw_lower_bound(costs) > delta
        unsure = ~too_far
        if unsure.any():
            exact = dtw_from_costs(costs[unsure])
            too_far[np.flatnonzero(unsure)] = exact > delta
        active = active[too_far]
        if active.size == 0:
            break
        delta_x[active] = m.shrink @ delta_x[active]
    else:  # pragma: no cover - only reachable with delta <= 0 and a non-zero draw
        delta_x[active] = 0.0
    return (reference + delta_x).reshape(n_demos, count, length, dims)
