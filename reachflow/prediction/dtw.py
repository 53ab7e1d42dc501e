"""Dynamic time warping distance, vectorised along anti-diagonals.

RTG (thesis 4.3.1) asks "is this generated trajectory within Δ of the demonstration?"
many times per learnt motion, so the distance must be cheap: the dynamic programme is
run one anti-diagonal at a time (every cell of a diagonal depends only on the two
previous diagonals), and over a whole batch of trajectories at once.

The distance is the classic one: the smallest sum of Euclidean point distances along a
monotone warping path that matches first to first and last to last.
"""

from __future__ import annotations

import numpy as np


def pairwise_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distances between the points of ``a`` (..., L, D) and ``b`` (..., M, D).

    Summed one coordinate at a time: RTG calls this on every shrink step, and the
    (..., L, M, D) difference array and its einsum cost three times as much."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    squares: np.ndarray | None = None
    for d in range(a.shape[-1]):
        step = a[..., :, None, d] - b[..., None, :, d]
        step *= step
        squares = step if squares is None else np.add(squares, step, out=squares)
    assert squares is not None, "points need at least one coordinate"
    return np.sqrt(squares, out=squares)


def dtw_from_costs(costs: np.ndarray) -> np.ndarray:
    """DTW distance for a batch of cost matrices ``costs`` (B, L, M) -> (B,).

    Diagonal ``k`` holds the cells ``(i, k - i)``; it is stored indexed by ``i`` with
    ``inf`` where the cell does not exist, so the three predecessors of ``(i, j)`` are
    ``prev[i-1]`` (up), ``prev[i]`` (left) and ``prev2[i-1]`` (diagonal).
    """
    costs = np.asarray(costs, dtype=float)
    if costs.ndim != 3:
        raise ValueError("costs must have shape (batch, L, M)")
    batch, n_rows, n_cols = costs.shape
    if n_rows == 0 or n_cols == 0:
        raise ValueError("DTW needs non-empty sequences")
    rows = np.arange(n_rows)
    inf_col = np.full((batch, 1), np.inf)
    prev2 = np.full((batch, n_rows), np.inf)
    prev = np.full((batch, n_rows), np.inf)
    prev[:, 0] = costs[:, 0, 0]
    for k in range(1, n_rows + n_cols - 1):
        lo = max(0, k - n_cols + 1)
        hi = min(n_rows - 1, k)
        i = rows[lo : hi + 1]
        up = np.concatenate((inf_col, prev[:, :-1]), axis=1)[:, lo : hi + 1]
        left = prev[:, lo : hi + 1]
        diag = np.concatenate((inf_col, prev2[:, :-1]), axis=1)[:, lo : hi + 1]
        current = np.full((batch, n_rows), np.inf)
        current[:, lo : hi + 1] = costs[:, i, k - i] + np.minimum(np.minimum(up, left), diag)
        prev2, prev = prev, current
    return prev[:, n_rows - 1].copy()


def dtw_distance(a: np.ndarray, b: np.ndarray) -> float:
    """DTW distance between two trajectories ``a`` (L, D) and ``b`` (M, D)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return float(dtw_from_costs(pairwise_distances(a, b)[None])[0])


def dtw_distances(reference: np.ndarray, batch: np.ndarray) -> np.ndarray:
    """DTW distance from ``reference`` (L, D) to each trajectory of ``batch`` (B, M, D)."""
    reference = np.asarray(reference, dtype=float)
    batch = np.asarray(batch, dtype=float)
    return dtw_from_costs(pairwise_distances(reference[None], batch))


def dtw_lower_bound(costs: np.ndarray) -> np.ndarray:
    """A cheap lower bound on DTW for cost matrices (B, L, M) -> (B,).

    Every warping path visits each row and each column at least once, so the distance is
    at least the sum of the row minima (and of the column minima). RTG uses it to skip
    the dynamic programme while a perturbation is still obviously too large.
    """
    return np.maximum(costs.min(axis=2).sum(axis=1), costs.min(axis=1).sum(axis=1))
