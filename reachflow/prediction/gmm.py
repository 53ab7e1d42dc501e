"""Gaussian mixtures: fitted with scikit-learn, stored and scored as plain arrays.

Keeping only the parameters (weights, means, Cholesky factors of the precisions) lets
the library persist without pickle and score a sample in a few vectorised numpy
operations, with no scikit-learn object on the prediction path.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass

import numpy as np

LOG_2PI = math.log(2.0 * math.pi)


@dataclass(frozen=True, eq=False)
class Mixture:
    """A full-covariance Gaussian mixture over D-dimensional points."""

    weights: np.ndarray
    """(K,) mixing weights, summing to 1."""
    means: np.ndarray
    """(K, D)."""
    precisions_cholesky: np.ndarray
    """(K, D, D): P_k with P_k P_kᵀ = Σ_k⁻¹ (scikit-learn's convention)."""

    def __post_init__(self) -> None:
        k, d = self.means.shape
        if self.weights.shape != (k,) or self.precisions_cholesky.shape != (k, d, d):
            raise ValueError("mixture arrays disagree on the number of components or dimensions")

    @property
    def n_components(self) -> int:
        return int(self.means.shape[0])

    @property
    def dims(self) -> int:
        return int(self.means.shape[1])

    def component_constants(self) -> np.ndarray:
        """log w_k + log|P_k| - D/2 log 2π: the part of each component's log density not
        depending on the point."""
        log_det = np.log(np.abs(np.diagonal(self.precisions_cholesky, axis1=1, axis2=2))).sum(1)
        return np.log(self.weights) + log_det - 0.5 * self.dims * LOG_2PI

    def log_density(self, points: np.ndarray) -> np.ndarray:
        """log p(x) for each row of ``points`` (N, D) -> (N,)."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        y = np.einsum("nd,kde->nke", points, self.precisions_cholesky) - np.einsum(
            "kd,kde->ke", self.means, self.precisions_cholesky
        )
        per_component = self.component_constants() - 0.5 * np.einsum("nke,nke->nk", y, y)
        top = per_component.max(axis=1, keepdims=True)
        return (top + np.log(np.exp(per_component - top).sum(axis=1, keepdims=True)))[:, 0]

    def total_log_likelihood(self, points: np.ndarray) -> float:
        """Σ log p(x_n): the joint log-likelihood of independent samples."""
        return float(self.log_density(points).sum())


def fit_mixture(
    points: np.ndarray,
    n_components: int,
    *,
    seed: int,
    means_init: np.ndarray | None = None,
    reg_covar: float = 1e-6,
    max_iter: int = 100,
) -> Mixture:
    """Fit a full-covariance mixture to ``points`` (N, D) with scikit-learn's EM.

    ``means_init`` (K, D) replaces k-means initialisation: starting from points spread
    along the demonstration is deterministic and several times faster. ``reg_covar``
    is added to every covariance's diagonal; the fused method uses it as a floor of
    the sensor's jitter.
    """
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture

    points = np.asarray(points, dtype=float)
    k = max(1, min(n_components, points.shape[0]))
    if means_init is not None:
        means_init = np.asarray(means_init, dtype=float)[:k]
    model = GaussianMixture(
        n_components=k,
        covariance_type="full",
        reg_covar=reg_covar,
        max_iter=max_iter,
        random_state=seed,
        means_init=means_init,
        # with means given, k-means would only seed the first responsibilities: a
        # random draw does that as well and costs nothing
        init_params="kmeans" if means_init is None else "random_from_data",
    )
    # EM on a few hundred points runs tiny 3×3 solves: a multi-threaded BLAS spends far
    # more time waking its threads than computing (8× slower on a busy 2-core machine)
    with warnings.catch_warnings(), _blas_controller().limit(limits=1, user_api="blas"):
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(points)
    return Mixture(
        weights=np.asarray(model.weights_, dtype=float),
        means=np.asarray(model.means_, dtype=float),
        precisions_cholesky=np.asarray(model.precisions_cholesky_, dtype=float),
    )


@functools.cache
def _blas_controller():  # type: ignore[no-untyped-def]
    """threadpoolctl's view of the loaded BLAS libraries; inspecting them costs about a
    millisecond, so it is done once."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def spread_along(trajectory: np.ndarray, count: int) -> np.ndarray:
    """``count`` points at evenly spaced sample indices of ``trajectory`` (L, D)."""
    idx = np.linspace(0, trajectory.shape[0] - 1, max(1, count)).round().astype(int)
    return np.asarray(trajectory, dtype=float)[idx]
