"""The reach shape pooled over motion classes (reachflow/prediction/shape.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_prediction_support import builtins, feed, layout, reach

from reachflow.prediction import make_predictor
from reachflow.prediction.shape import (
    PROGRESS_TAIL,
    ReachShape,
    ShapeScorer,
    chord_coordinates,
)
from reachflow.workcell.model import PredictionConfig

HOST = builtins()


def test_chord_coordinates_along_x():
    # chord (0,0) -> (1,0): a point half-way, 10 cm to the left (+y), 20 cm up
    s, lat, h, length = chord_coordinates(
        np.array([0.5, 0.1, 0.2]), np.zeros(3), np.array([[1.0, 0.0]])
    )
    assert (s[0], lat[0], h[0], length[0]) == pytest.approx((0.5, 0.1, 0.2, 1.0))


def test_chord_coordinates_rotated_and_scaled():
    # travelling +y over 2 m: left of travel is -x, so x = 0.9 is 0.1 m left = 0.05 chords
    s, lat, h, length = chord_coordinates(
        np.array([0.9, 2.0, 0.85]), np.array([1.0, 1.0, 0.8]), np.array([[1.0, 3.0]])
    )
    assert (s[0], lat[0], h[0], length[0]) == pytest.approx((0.5, 0.05, 0.05, 2.0))


def straight_paths(n: int, lift: float = 0.1) -> list[tuple[np.ndarray, np.ndarray]]:
    """Straight reaches from the origin along +x of various lengths, lifting ``lift``."""
    paths = []
    for i in range(n):
        length = 0.3 + 0.1 * i
        s = np.linspace(0.0, 1.0, 24)
        path = np.stack([s * length, np.zeros_like(s), lift * np.sin(np.pi * s)], axis=1)
        paths.append((path, np.array([length, 0.0, 0.0])))
    return paths


def test_pooled_shape_learns_the_lift_profile():
    shape = ReachShape.from_paths(straight_paths(20))
    assert shape.reaches == 20
    # mid-reach the pooled height is close to the 10 cm lift (the prior pulls a little)
    assert shape.h_mean[5] == pytest.approx(0.1, abs=0.01)
    assert abs(shape.lat_mean[5]) < 1e-9


def test_shape_prefers_the_target_whose_chord_the_hand_is_on():
    shape = ReachShape.from_paths(straight_paths(10))
    start = np.zeros(3)
    centres = np.array([[0.6, 0.0], [0.0, 0.6]])  # ahead, and 90 degrees to the left
    x = np.array([0.3, 0.01, 0.1])  # half-way ahead, lifted as learnt
    log_p = shape.log_densities(x, start, centres, jitter_m=0.01)
    assert log_p[0] - log_p[1] > 5.0


@pytest.mark.parametrize("length", [0.4, 0.9])
def test_density_integrates_to_one_plus_progress_tails(length):
    # The 1/L^2 Jacobian makes the density over positions integrate to the mass of p(s):
    # 1 on [0, 1] plus two half-Gaussian tails of std PROGRESS_TAIL (jitter 0), whatever
    # the chord length; without it a short chord would be favoured.
    shape = ReachShape.from_paths(straight_paths(10))
    xs = np.linspace(-0.3 * length, 1.3 * length, 161)
    ys = np.linspace(-0.6 * length, 0.6 * length, 121)
    zs = np.linspace(-0.3, 0.5, 81)
    grid = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1)
    log_p = shape.log_densities(grid, np.zeros(3), np.array([[length, 0.0]]), jitter_m=0.0)
    cell = (xs[1] - xs[0]) * (ys[1] - ys[0]) * (zs[1] - zs[0])
    mass = float(np.exp(log_p[0]).sum() * cell)
    assert mass == pytest.approx(1.0 + PROGRESS_TAIL * math.sqrt(2.0 * math.pi), rel=0.03)


def test_fused_pools_every_class_into_the_shape_and_still_predicts_right():
    config = PredictionConfig(method="fused", options={"shape_weight": 0.5})
    p = make_predictor(HOST, config, layout(), seed=3)
    areas = layout()
    for i, (o, t) in enumerate([("N", "A"), ("N", "B"), ("N", "C"), ("A", "B")]):
        times, positions = reach(areas, o, t, noise_m=0.005, seed=100 + i)
        assert p.learn(o, t, times, positions) is True
    times, positions = reach(areas, "N", "B", noise_m=0.005, seed=7)
    decisions = feed(p, "N", times, positions)
    assert p._cand.shape is not None and p._cand.shape.reaches == 4  # A->B pooled too
    late = decisions[int(0.66 * len(decisions)) :]
    assert all(d.target == "B" for d in late)


def test_per_reach_scorer_matches_the_general_density():
    shape = ReachShape.from_paths(straight_paths(6))
    start = np.array([0.05, -0.02, 0.8])
    centres = np.array([[0.6, 0.1], [0.1, 0.7], [-0.4, 0.0]])
    scorer = ShapeScorer(shape, start, centres, jitter_m=0.02)
    for x in ([0.3, 0.05, 0.9], [-0.2, 0.3, 0.8], [0.7, 0.1, 0.85]):
        point = np.array(x)
        expected = shape.log_densities(point, start, centres, jitter_m=0.02)
        assert scorer(*point) == pytest.approx(list(expected))
