"""Random trajectory generation and DTW (thesis 4.3.1)."""

from __future__ import annotations

import numpy as np
import pytest

from reachflow.prediction.dtw import (
    dtw_distance,
    dtw_distances,
    dtw_lower_bound,
    pairwise_distances,
)
from reachflow.prediction.rtg import generate_trajectories, rtg_matrices, second_difference_matrix


def naive_dtw(a: np.ndarray, b: np.ndarray) -> float:
    """The textbook O(n·m) recursion, cell by cell."""
    n, m = len(a), len(b)
    d = np.full((n + 1, m + 1), np.inf)
    d[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            cost = float(np.linalg.norm(a[i - 1] - b[j - 1]))
            d[i, j] = cost + min(d[i - 1, j], d[i, j - 1], d[i - 1, j - 1])
    return float(d[n, m])


def demonstration(length: int = 24) -> np.ndarray:
    s = np.linspace(0.0, 1.0, length)
    return np.stack([0.3 + 0.45 * s, -0.35 * s, 0.8 + 0.1 * np.sin(np.pi * s)], axis=1)


def test_second_difference_matrix_shape_and_entries():
    a = second_difference_matrix(5)
    assert a.shape == (7, 5)
    for j in range(5):
        column = np.zeros(7)
        column[j : j + 3] = [1.0, -2.0, 1.0]
        np.testing.assert_array_equal(a[:, j], column)


def test_second_difference_of_a_straight_line_vanishes_inside():
    a = second_difference_matrix(6)
    line = np.arange(6, dtype=float)
    # rows 2..5 see three consecutive samples of a line: zero curvature
    np.testing.assert_allclose((a @ line)[2:6], 0.0, atol=1e-12)


@pytest.mark.parametrize("length", [3, 10, 31])
def test_shrink_matrix_columns_peak_at_one_over_length(length):
    m = rtg_matrices(length)
    np.testing.assert_allclose(m.shrink.max(axis=0), 1.0 / length, rtol=1e-12)
    a = second_difference_matrix(length)
    np.testing.assert_allclose(m.covariance @ (a.T @ a), np.eye(length), atol=1e-6)


@pytest.mark.parametrize("seed", range(5))
def test_dtw_matches_naive_reference(seed):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(rng.integers(1, 15), 3))
    b = rng.normal(size=(rng.integers(1, 15), 3))
    assert dtw_distance(a, b) == pytest.approx(naive_dtw(a, b), rel=1e-12)


def test_batched_dtw_matches_single_and_is_bounded_below():
    rng = np.random.default_rng(7)
    ref = rng.normal(size=(9, 2))
    batch = rng.normal(size=(6, 12, 2))
    batched = dtw_distances(ref, batch)
    singles = [naive_dtw(ref, b) for b in batch]
    np.testing.assert_allclose(batched, singles, rtol=1e-12)
    bounds = dtw_lower_bound(pairwise_distances(ref[None], batch))
    assert np.all(bounds <= batched + 1e-12)


def test_dtw_of_identical_and_time_stretched_paths_is_zero():
    x = demonstration(10)
    assert dtw_distance(x, x) == 0.0
    stretched = np.repeat(x, 2, axis=0)  # same path, every sample held twice
    assert dtw_distance(x, stretched) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("delta", [0.05, 0.3, 1.0])
def test_every_generated_trajectory_is_within_delta(delta):
    x = demonstration()
    out = generate_trajectories(x, 30, delta, np.random.default_rng(1))
    assert out.shape == (30, *x.shape)
    assert all(naive_dtw(x, y) <= delta + 1e-9 for y in out)
    # and they do differ from the demonstration (RTG is not a copy)
    assert np.all(np.abs(out - x).max(axis=(1, 2)) > 0)


def test_generated_trajectories_are_smooth():
    x = demonstration()
    out = generate_trajectories(x, 30, 0.5, np.random.default_rng(2))
    perturbation = out - x
    rough = np.random.default_rng(3).normal(size=perturbation.shape)
    rough *= perturbation.std() / rough.std()  # white noise of the same size
    curvature = np.abs(np.diff(perturbation, n=2, axis=1)).mean()
    curvature_rough = np.abs(np.diff(rough, n=2, axis=1)).mean()
    assert curvature < 0.1 * curvature_rough


def test_same_seed_same_trajectories_other_seed_other():
    x = demonstration()
    a = generate_trajectories(x, 10, 0.4, np.random.default_rng(11))
    b = generate_trajectories(x, 10, 0.4, np.random.default_rng(11))
    c = generate_trajectories(x, 10, 0.4, np.random.default_rng(12))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
