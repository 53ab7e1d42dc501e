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
    if count < 1:
        return np.empty((0, *x.shape))
    length, dims = x.shape
    m = rtg_matrices(length)
    # columns θ_i ~ N(0, R⁻¹): R⁻¹ = F Fᵀ, so F·z with z ~ N(0, I) per column
    noise = rng.standard_normal((count, length, dims))
    delta_x = np.einsum("ij,bjd->bid", m.covariance_factor, noise)
    active = np.arange(count)
    for _ in range(MAX_SHRINK_STEPS + 1):
        costs = pairwise_distances(x[None], x[None] + delta_x[active])
        too_far = dtw_lower_bound(costs) > delta
        unsure = ~too_far
        if unsure.any():
            exact = dtw_from_costs(costs[unsure])
            too_far[np.flatnonzero(unsure)] = exact > delta
        active = active[too_far]
        if active.size == 0:
            break
        delta_x[active] = np.einsum("ij,bjd->bid", m.shrink, delta_x[active])
    else:  # pragma: no cover - only reachable with delta <= 0 and a non-zero draw
        delta_x[active] = 0.0
    return x[None] + delta_x
