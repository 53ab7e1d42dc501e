"""The operator's measured reach-to-reach variation, and the mixture blur it sets."""

from __future__ import annotations

import math

import numpy as np
from test_prediction_support import builtins, layout, reach

from reachflow.prediction import make_predictor
from reachflow.prediction.variation import OperatorVariation, by_arc_length, relative_deviation
from reachflow.workcell.model import PredictionConfig

HOST = builtins()


def straight(length: float = 0.4, points: int = 40, *, ease: bool = False) -> np.ndarray:
    """A straight reach along x; ``ease``: sampled densely at both ends (slow start and
    stop, as a real reach is timed), the same path."""
    s = np.linspace(0.0, 1.0, points)
    if ease:
        s = 10 * s**3 - 15 * s**4 + 6 * s**5  # minimum-jerk progress
    return np.stack([length * s, np.zeros_like(s), np.zeros_like(s)], axis=1)


def test_arc_length_resampling_spaces_points_evenly_along_the_path():
    path = straight(ease=True)
    even = by_arc_length(path, 11)
    steps = np.linalg.norm(np.diff(even, axis=0), axis=1)
    assert np.allclose(steps, 0.04, atol=1e-9)


def test_the_same_path_timed_differently_does_not_deviate():
    """Timing is not variation: the mixtures are over position only."""
    assert relative_deviation(straight(ease=True), straight()) < 1e-9


def test_a_different_start_in_the_origin_is_not_variation():
    """The mixtures are anchored where the reach starts: an earlier reach that set off
    3 cm to the side, converging on the same target, does not deviate."""
    later = straight()
    share = np.linspace(0.0, 1.0, later.shape[0])[:, None]
    earlier = later + (1.0 - share) * np.array([0.0, 0.03, 0.0])
    assert relative_deviation(later, earlier) < 1e-3


def test_a_bow_deviates_by_its_rms_over_the_reach_length():
    """A sideways bow of h (a half sine) is h/sqrt(2) RMS from the straight path."""
    later = straight(points=200)
    share = np.linspace(0.0, 1.0, 200)
    earlier = later.copy()
    earlier[:, 1] = 0.02 * np.sin(math.pi * share)
    expected = 0.02 / math.sqrt(2.0) / 0.4
    assert math.isclose(relative_deviation(later, earlier, points=200), expected, rel_tol=0.05)


def test_blur_is_the_prior_until_a_motion_repeats_then_follows_the_variation():
    variation = OperatorVariation()
    path = straight(length=0.5)
    bounds = {"per_deviation": 1.5, "floor_m": 0.01, "prior_m": 0.04}
    assert variation.relative is None
    assert variation.blur_m(path, **bounds) == 0.04
    later = straight(points=200, length=0.5)
    bowed = later.copy()
    bowed[:, 1] = 0.02 * np.sin(math.pi * np.linspace(0.0, 1.0, 200))
    variation.observe(later, bowed)
    relative = variation.relative
    assert relative is not None and 0.02 < relative < 0.03
    assert math.isclose(variation.blur_m(path, **bounds), 1.5 * relative * 0.5)
    # a short class of the same operator gets the floor; a long one at most the prior
    assert variation.blur_m(straight(length=0.1), **bounds) == 0.01
    assert variation.blur_m(straight(length=5.0), **bounds) == 0.04
    # 0 switches it off
    assert variation.blur_m(path, **{**bounds, "per_deviation": 0.0}) == 0.04


def test_variation_pools_the_recent_repeats_by_their_median():
    variation = OperatorVariation(recent=3)
    later = straight(points=200)
    share = np.linspace(0.0, 1.0, 200)
    for bow in (0.2, 0.01, 0.01, 0.01):  # one wild repeat, then three consistent ones
        bowed = later.copy()
        bowed[:, 1] = bow * np.sin(math.pi * share)
        variation.observe(later, bowed)
    assert variation.relative < 0.03  # the wild one has left the recent three


def smallest_variance(motion) -> float:  # type: ignore[no-untyped-def]
    """The smallest variance of any component of the class's mixture, in any direction."""
    chol = motion.mixture.precisions_cholesky
    precision = np.einsum("kij,klj->kil", chol, chol)
    return float(np.linalg.eigvalsh(np.linalg.inv(precision)).min())


def learn_repeats(noise_m: float, lift_jitter_m: float, **options) -> float:  # type: ignore[no-untyped-def]
    """A class learnt from three reaches of one operator; its smallest variance."""
    areas = layout()
    p = make_predictor(
        HOST, PredictionConfig(method="fused", options=options), areas, seed=3
    )
    rng = np.random.default_rng(5)
    for i in range(3):
        lift = 0.08 + lift_jitter_m * rng.standard_normal()
        times, positions = reach(areas, "N", "A", noise_m=noise_m, seed=300 + i, lift_m=lift)
        p.learn("N", "A", times, positions)
    return smallest_variance(p.library.get("N", "A"))


def test_an_operator_who_repeats_the_path_gets_sharper_mixtures():
    """The blur is added to every covariance, so it bounds the smallest variance: a
    consistent operator's class is refitted with less of it than the cautious prior."""
    consistent = learn_repeats(0.002, 0.002)
    fixed = learn_repeats(0.002, 0.002, blur_per_deviation=0.0)
    assert fixed >= 0.04**2 * 0.99  # the prior blur, always
    assert consistent < 0.5 * fixed


def test_an_operator_whose_paths_vary_keeps_the_cautious_blur():
    varying = learn_repeats(0.002, 0.06)  # lifts 2-14 cm: a large relative deviation
    assert varying >= 0.04**2 * 0.99


def judged(name: str, **options):  # type: ignore[no-untyped-def]
    """The fused method's figures on an evaluation workcell, with prediction options."""
    from pathlib import Path

    from reachflow.compare import evaluate_workcell
    from reachflow.host import load_host
    from reachflow.workcell import check_workcell
    from reachflow.workcell.overrides import parse_overrides

    host = load_host()
    path = Path(__file__).resolve().parent.parent / "workcells" / "eval" / f"{name}.yaml"
    sets = [f"prediction.options.{k}={v}" for k, v in options.items()]
    workcell = check_workcell(path, host, parse_overrides(sets)).workcell
    return evaluate_workcell(workcell, host, ["fused"])["methods"]["fused"]


def test_a_consistent_operator_is_called_earlier_with_the_measured_blur():
    """The point of measuring it: on close targets the fixed 4-cm blur hides the first
    centimetres of a reach; the simulated operator repeats its paths (relative deviation
    about 5 %), so its classes are blurred less and the calls come earlier (in this
    session at the cost of two wrong calls of 50: docs/prediction.md has it over seeds)."""
    fixed = judged("table-7", blur_per_deviation=0)
    measured = judged("table-7")
    assert measured["median_lead_s"] > fixed["median_lead_s"]
    assert measured["in_time"] >= fixed["in_time"]
    assert measured["wrong"] <= fixed["wrong"] + 2


def test_the_real_wrist_is_called_in_time_more_often_with_the_measured_blur():
    fixed = judged("real/real-assembly-h1", blur_per_deviation=0)
    measured = judged("real/real-assembly-h1")
    assert measured["in_time"] > fixed["in_time"]
    assert measured["wrong"] == 0
