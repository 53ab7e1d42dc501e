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


EM_TOL = 1e-3
"""Stop when the mean log-likelihood per point gains less than this (scikit-learn's)."""
EM_MAX_ITER = 100
COUNT_FLOOR = 10 * np.finfo(float).eps
"""Added to each component's responsibility sum, as scikit-learn does (an empty one)."""


def em_mixture(
    points: np.ndarray,
    *,
    start: Mixture | None = None,
    means_init: np.ndarray | None = None,
    n_components: int = 1,
    reg_covar: float = 1e-6,
    max_iter: int = EM_MAX_ITER,
    tol: float = EM_TOL,
) -> Mixture:
    """Expectation-maximisation for a full-covariance mixture, in plain numpy.

    The fused method's fit. It starts from ``start`` when the class already has a
    model (a refit: its kept reaches overlap the last fit's, so EM begins next to the
    answer and stops after a few iterations), else from ``means_init`` with equal
    weights and the points' covariance. scikit-learn's ``GaussianMixture`` is the same
    algorithm (same regularisation, same stopping rule) but costs a few milliseconds of
    checks and bookkeeping per call and per iteration that a few hundred 3-D points do not
    need; here a fit of 600 points costs a few milliseconds in all, so a busy session's
    refits no longer dominate its replay.
    """
    x = np.asarray(points, dtype=float)
    n, d = x.shape
    eye = np.eye(d)
    if start is not None:
        weights, means = start.weights.copy(), start.means.copy()
        precision = np.einsum("kij,klj->kil", start.precisions_cholesky, start.precisions_cholesky)
        covariances = np.linalg.inv(precision)
    else:
        if means_init is None:
            raise ValueError("em_mixture needs a start mixture or initial means")
        means = np.asarray(means_init, dtype=float)[: max(1, min(n_components, n))].copy()
        k = means.shape[0]
        weights = np.full(k, 1.0 / k)
        spread = np.atleast_2d(np.cov(x, rowvar=False)) + reg_covar * eye
        covariances = np.broadcast_to(spread, (k, d, d)).copy()
    chol = _precisions_cholesky(covariances)
    previous = -np.inf
    for _ in range(max_iter):
        log_prob = _log_weighted_densities(x, weights, means, chol)
        top = log_prob.max(axis=1, keepdims=True)
        log_norm = top + np.log(np.exp(log_prob - top).sum(axis=1, keepdims=True))
        resp = np.exp(log_prob - log_norm)
        mean_ll = float(log_norm.mean())
        counts = resp.sum(axis=0) + COUNT_FLOOR
        means = (resp.T @ x) / counts[:, None]
        diff = x[None, :, :] - means[:, None, :]
        # Σ_k = Σ_n r_nk d_nk d_nkᵀ as K batched products (a 3-operand einsum: 5x slower)
        weighted = resp.T[:, :, None] * diff
        covariances = (weighted.transpose(0, 2, 1) @ diff) / counts[:, None, None]
        covariances += reg_covar * eye
        weights = counts / counts.sum()
        chol = _precisions_cholesky(covariances)
        if abs(mean_ll - previous) < tol:
            break
        previous = mean_ll
    return Mixture(weights=weights, means=means, precisions_cholesky=chol)


def _precisions_cholesky(covariances: np.ndarray) -> np.ndarray:
    """P_k with P_k P_kᵀ = Σ_k⁻¹ (scikit-learn's convention): the transposed inverse of
    Σ_k's lower Cholesky factor."""
    lower = np.linalg.cholesky(covariances)
    return np.linalg.inv(lower).transpose(0, 2, 1)


def _log_weighted_densities(
    x: np.ndarray, weights: np.ndarray, means: np.ndarray, chol: np.ndarray
) -> np.ndarray:
    """log w_k + log N(x_n | μ_k, Σ_k), (N, K)."""
    # (K, N, D): x·P_k - μ_k·P_k, by batched products rather than einsum (the fit's
    # inner loop: every EM iteration)
    y = (x @ chol) - (means[:, None, :] @ chol)
    log_det = np.log(np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)
    d = x.shape[1]
    squares = (y * y).sum(axis=2).T
    return np.log(weights) + log_det - 0.5 * (d * LOG_2PI + squares)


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
