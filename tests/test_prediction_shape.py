"""The reach shape pooled over motion classes (reachflow/prediction/shape.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_prediction_support import builtins, feed, layout, reach

from reachflow.prediction import make_predictor
from reachflow.prediction.shape import (
    PROGRESS_TAIL,
    TABLES,
    PathStats,
    ReachShape,
    ShapePool,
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


def bent_paths(n: int, seed: int, centre: np.ndarray) -> list[np.ndarray]:
    """Noisy reaches from near (0.3, 0, 0.8) to ``centre``, each bowed and lifted its own
    way: sums whose last bits depend on the order they are added in."""
    rng = np.random.default_rng(seed)
    paths = []
    for _ in range(n):
        s = np.linspace(0.0, 1.0, 30)[:, None]
        start = np.array([0.3, 0.0, 0.8]) + rng.normal(0.0, 0.02, 3)
        path = start + s * (centre - start) + rng.normal(0.0, 0.005, (30, 3))
        path[:, 1] += rng.uniform(-0.1, 0.1) * np.sin(np.pi * s[:, 0])
        path[:, 2] += rng.uniform(0.02, 0.2) * np.sin(np.pi * s[:, 0])
        paths.append(path)
    return paths


def same_shape(a: ReachShape, b: ReachShape) -> bool:
    """Bit for bit: every pooled sum and what is derived from them."""
    names = (*TABLES, "lat_mean", "lat_var", "h_mean", "h_var")
    return a.reaches == b.reaches and all(
        np.array_equal(getattr(a, name), getattr(b, name)) for name in names
    )


CENTRES = {
    "A": np.array([0.75, -0.35, 0.8]),
    "B": np.array([0.75, 0.35, 0.8]),
    "C": np.array([1.10, 0.0, 0.8]),
}


def test_pooling_from_stats_adds_the_reaches_one_by_one_bit_for_bit():
    paths = [(p, CENTRES[t]) for t in CENTRES for p in bent_paths(40, len(t), CENTRES[t])]
    one_by_one = ReachShape.from_paths(paths)  # ReachShape.add, reach after reach
    pooled = ReachShape.from_stats(PathStats.of(p, c) for p, c in paths)
    assert pooled.reaches == 120
    assert same_shape(pooled, one_by_one)
    assert same_shape(ReachShape.from_stats([]), ReachShape())


def test_shape_pool_equals_pooling_from_scratch_after_adds_and_drops(monkeypatch):
    a, b, c = (bent_paths(6, seed, CENTRES[t]) for seed, t in enumerate("ABC"))
    short = np.array([[0.3, 0.0, 0.8], [0.31, 0.0, 0.8], [0.32, 0.0, 0.8]])  # not pooled
    kept_a, kept_c = a[2:6], [short, c[0]]
    steps: list[tuple[dict[str, list[np.ndarray]], int]] = [
        # (each class's kept reaches, how many of them the pool has not seen)
        ({"A": a[:1]}, 1),
        ({"A": a[:1], "B": b[:2]}, 2),  # a new class
        ({"A": a[:2], "B": b[:2]}, 1),  # a refit: one reach more
        ({"A": a[1:4], "B": b[:2]}, 2),  # history full: the oldest dropped
        ({"A": a[1:4], "B": b[:2], "C": [short, c[0]]}, 2),
        ({"A": a[1:4], "C": [short, c[0]]}, 0),  # a class no longer pooled
        ({"C": kept_c, "A": kept_a}, 2),
        ({"A": kept_a, "C": kept_c}, 0),  # the same classes in another order
    ]
    expected = [
        ReachShape.from_paths((p, CENTRES[key]) for key, paths in groups.items() for p in paths)
        for groups, _ in steps
    ]
    computed: list[np.ndarray] = []
    of = PathStats.of
    monkeypatch.setattr(
        PathStats,
        "of",
        classmethod(lambda cls, path, centre: computed.append(path) or of(path, centre)),
    )
    pool = ShapePool()
    for (groups, new), scratch in zip(steps, expected, strict=True):
        computed.clear()
        shape = pool.shape((key, paths, CENTRES[key]) for key, paths in groups.items())
        assert len(computed) == new
        assert same_shape(shape, scratch)
    again = pool.shape((key, paths, CENTRES[key]) for key, paths in steps[-1][0].items())
    assert again is shape  # nothing changed: the same shape, nothing pooled
