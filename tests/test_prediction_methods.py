"""The thesis and fused methods on clean synthetic reaches."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_prediction_support import Window, builtins, feed, layout, reach

from reachflow.prediction import Decision, PredictionOptionsError, make_predictor
from reachflow.prediction.fused import FusedPredictor, MotionFilter, clean_demonstration
from reachflow.prediction.gmm import Mixture, fit_mixture
from reachflow.workcell.model import PredictionConfig

HOST = builtins()


def predictor(method: str, **options):  # type: ignore[no-untyped-def]
    return make_predictor(HOST, PredictionConfig(method=method, options=options), layout(), seed=3)


def teach(p, pairs, **kw):  # type: ignore[no-untyped-def]
    areas = layout()
    for i, (o, t) in enumerate(pairs):
        times, positions = reach(areas, o, t, noise_m=0.005, seed=100 + i, **kw)
        assert p.learn(o, t, times, positions) is True


def test_mixture_density_matches_a_gaussian_by_hand():
    # one component, diagonal covariance diag(σ²): log N(x) written out
    sigma = np.array([0.1, 0.2, 0.3])
    m = Mixture(np.array([1.0]), np.array([[1.0, 2.0, 3.0]]), np.diag(1 / sigma)[None])
    x = np.array([[1.1, 1.8, 3.3]])
    z = (x[0] - [1.0, 2.0, 3.0]) / sigma
    expected = -0.5 * (z @ z) - np.log(sigma).sum() - 1.5 * math.log(2 * math.pi)
    assert m.log_density(x)[0] == pytest.approx(expected, rel=1e-12)


def test_fitted_mixture_scores_like_scikit_learn():
    from sklearn.mixture import GaussianMixture

    pts = np.random.default_rng(0).normal(size=(300, 3))
    ours = fit_mixture(pts, 3, seed=0)
    ref = GaussianMixture(3, covariance_type="full", random_state=0).fit(pts)
    np.testing.assert_allclose(ours.log_density(pts[:20]), ref.score_samples(pts[:20]))


@pytest.mark.parametrize("method", ["thesis", "fused"])
@pytest.mark.parametrize("target", ["A", "B", "C"])
def test_clean_reach_is_predicted_right(method, target):
    p = predictor(method)
    teach(p, [("N", "A"), ("N", "B"), ("N", "C")])
    times, positions = reach(layout(), "N", target, noise_m=0.005, seed=7)
    decisions = feed(p, "N", times, positions)
    # by two thirds of the reach the hand's destination is clear
    late = decisions[int(0.66 * len(decisions)) :]
    assert all(d.target == target for d in late)
    assert late[-1].scores[target] > 0.9
    assert sum(late[-1].scores.values()) == pytest.approx(1.0)


def test_thesis_names_an_area_on_every_sample_and_scores_every_class():
    p = predictor("thesis")
    teach(p, [("N", "A"), ("C", "B")])
    times, positions = reach(layout(), "N", "A", noise_m=0.005, seed=8)
    decisions = feed(p, "N", times, positions)
    assert all(d.target is not None for d in decisions)
    assert all(set(d.scores) == {"A", "B"} for d in decisions)


def test_fused_scores_only_classes_from_the_origin():
    p = predictor("fused", novel_targets=False)  # learnt targets only
    teach(p, [("N", "A"), ("C", "B"), ("C", "N")])
    # a reach from N that looks like nothing learnt: still only N's classes are scored
    times, positions = reach(layout(), "N", "B", noise_m=0.005, seed=9)
    decisions = feed(p, "N", times, positions)
    assert all(set(d.scores) <= {"A"} for d in decisions)
    times, positions = reach(layout(), "C", "N", noise_m=0.005, seed=10)
    decisions = feed(p, "C", times, positions)
    assert {k for d in decisions for k in d.scores} == {"B", "N"}
    assert decisions[-1].target == "N"


def test_fused_with_novel_targets_considers_unlearnt_areas():
    p = predictor("fused", novel_targets=True)
    teach(p, [("N", "A")])
    times, positions = reach(layout(), "N", "B", noise_m=0.005, seed=11)
    decisions = feed(p, "N", times, positions)
    assert set(decisions[-1].scores) == {"A", "B", "C"}
    assert decisions[-1].target != "A"


def test_fused_is_undecided_until_margin_then_holds_until_release():
    p = predictor("fused", margin=0.9, release=0.6, novel_targets=False)
    teach(p, [("N", "A"), ("N", "B")])
    p.begin_reach("N", 0.0, np.array([0.36, 0.0, 0.8]))
    steps = [
        ([0.5, 0.5], None),  # nothing known yet
        ([0.85, 0.15], None),  # leaning to A, below the margin
        ([0.92, 0.08], "A"),  # margin reached
        ([0.7, 0.3], "A"),  # below margin, above release: hysteresis keeps A
        ([0.55, 0.45], None),  # below release: withdrawn
        ([0.05, 0.95], "B"),  # straight to B once B reaches the margin
        ([0.35, 0.65], "B"),
    ]
    targets = p._cand.targets
    assert targets == ["A", "B"]
    for probs, expected in steps:
        decision = p._decide(probs, probs)
        p._decision = decision
        assert decision.target == expected, probs


def test_fused_first_samples_after_leaving_are_undecided_between_two_classes():
    p = predictor("fused")
    teach(p, [("N", "A"), ("N", "B")])
    times, positions = reach(layout(), "N", "A", noise_m=0.0)
    decisions = feed(p, "N", times, positions, upto=3)
    assert all(d.target is None for d in decisions)


def test_fused_adapts_a_known_class_and_reports_it_as_not_new():
    p = predictor("fused", history=3, adapt_every=1)
    teach(p, [("N", "A")])
    areas = layout()
    before = p.library.get("N", "A").mixture
    for i in range(4):
        times, positions = reach(areas, "N", "A", noise_m=0.005, seed=200 + i, lift_m=0.15)
        assert p.learn("N", "A", times, positions) is False
    motion = p.library.get("N", "A")
    assert motion.reaches == 5
    assert len(motion.demonstrations) == 3  # history bound
    assert not np.allclose(motion.mixture.means, before.means)


def test_fused_refits_a_settled_class_only_every_adapt_every_reaches():
    p = predictor("fused", history=2, adapt_every=3)
    teach(p, [("N", "A")])
    areas = layout()
    fits = []
    for i in range(5):  # reaches 2..6 of the class
        times, positions = reach(areas, "N", "A", noise_m=0.005, seed=300 + i)
        before = p.library.get("N", "A").mixture
        p.learn("N", "A", times, positions)
        fits.append(p.library.get("N", "A").mixture is not before)
    # reach 2 is within history (2); after that only reaches 3 and 6 are multiples of 3
    assert fits == [True, True, False, False, True]
    motion = p.library.get("N", "A")
    assert motion.reaches == 6
    assert len(motion.demonstrations) == 2  # the latest two, including the waiting ones


def test_thesis_never_relearns_and_frozen_never_learns():
    p = predictor("thesis")
    teach(p, [("N", "A")])
    model = p.library.get("N", "A").mixture
    times, positions = reach(layout(), "N", "A", lift_m=0.2)
    assert p.learn("N", "A", times, positions) is False
    assert p.library.get("N", "A").mixture is model
    frozen = make_predictor(HOST, PredictionConfig(method="fused", learn="frozen"), layout())
    assert frozen.learn("N", "A", times, positions) is False
    assert len(frozen.library) == 0 and not frozen.library.dirty


def test_learning_is_reproducible_for_a_seed():
    a, b = predictor("fused"), predictor("fused")
    teach(a, [("N", "A")])
    teach(b, [("N", "A")])
    np.testing.assert_array_equal(
        a.library.get("N", "A").mixture.means, b.library.get("N", "A").mixture.means
    )


def test_empty_library_gives_no_decision():
    for method, options in (("thesis", {}), ("fused", {"novel_targets": False})):
        p = predictor(method, **options)
        times, positions = reach(layout(), "N", "A")
        assert all(d == Decision(None, {}) for d in feed(p, "N", times, positions))


def test_fused_calls_a_first_reach_by_its_heading_with_nothing_learnt():
    # The default: a robot meets the first reach of a pair too, though no class knows it.
    p = predictor("fused")
    times, positions = reach(layout(), "N", "A", noise_m=0.005, seed=12)
    decisions = feed(p, "N", times, positions)
    named = [d.target for d in decisions if d.target is not None]
    assert named and set(named) == {"A"}
    assert decisions[0].target is None  # not before the hand has moved


def test_motion_filter_rejects_a_depth_outlier_but_follows_a_real_jump():
    f = MotionFilter(0.0, np.array([0.0, 0.0, 0.8]), window_s=0.15, outlier_m=0.1)
    assert f.accept(0.033, 0.02, 0.0, 0.8)
    assert not f.accept(0.066, 0.5, 0.0, 0.3)  # 0.7 m off: outlier
    assert f.accept(0.1, 0.06, 0.0, 0.8)
    # three misses in a row: the hand really is over there now
    results = [f.accept(0.133 + 0.033 * i, 0.6, 0.0, 0.8) for i in range(3)]
    assert results == [False, False, True]


def test_demonstration_cleaning_drops_outliers_and_resamples():
    times, positions = reach(layout(), "N", "A", noise_m=0.0)
    spoiled = positions.copy()
    spoiled[10] += [0.4, 0.0, -0.3]
    demo = clean_demonstration(times, spoiled, points=20, window_s=0.15, outlier_m=0.1)
    assert demo is not None and demo.shape == (20, 3)
    # no point of the cleaned path is near the outlier
    assert np.min(np.linalg.norm(demo - spoiled[10], axis=1)) > 0.2
    np.testing.assert_allclose(demo[0], positions[0])
    np.testing.assert_allclose(demo[-1], positions[-1])


def test_fused_ignores_an_outlier_mid_reach():
    p = predictor("fused")
    teach(p, [("N", "A"), ("N", "B")])
    times, positions = reach(layout(), "N", "A", noise_m=0.003, seed=5)
    clean = feed(p, "N", times, positions)
    spoiled = positions.copy()
    spoiled[15] = [1.2, 0.35, 0.2]  # far off, on B's side
    noisy = feed(p, "N", times, spoiled)
    assert [d.target for d in noisy] == [d.target for d in clean]


@pytest.mark.parametrize(
    ("options", "fragment"),
    [
        ({"margn": 0.9}, "did you mean 'margin'"),
        ({"margin": 1.5}, "prediction.options.margin: 1.5 is too large; expected a number"),
        ({"adapt": "yes"}, "prediction.options.adapt: 'yes' is a string; expected true or false"),
        ({"history": 2.5}, "expected an integer"),
        ({"margin": 0.7, "release": 0.8}, "release: must not exceed margin"),
    ],
)
def test_bad_options_are_one_line_errors(options, fragment):
    with pytest.raises(PredictionOptionsError, match=fragment) as info:
        make_predictor(HOST, PredictionConfig(method="fused", options=options), layout())
    assert "\n" not in str(info.value)


def test_unknown_method_is_refused():
    with pytest.raises(PredictionOptionsError, match="unknown method 'magic'"):
        make_predictor(HOST, PredictionConfig(method="magic"), layout())


def test_fused_cost_per_update_does_not_grow_with_the_window():
    # fused reads the window once per reach, at its first sample, to warm the kinematic
    # evidence's estimator on the last 0.5 s before it; with that evidence off, never:
    # a window that explodes when read proves it
    class Exploding:
        def times(self):  # type: ignore[no-untyped-def]
            raise AssertionError("fused read the window")

        positions = times

    class Counting:
        def __init__(self, times, positions):  # type: ignore[no-untyped-def]
            self._t, self._x, self.reads = times, positions, 0

        def times(self):  # type: ignore[no-untyped-def]
            self.reads += 1
            return self._t

        def positions(self):  # type: ignore[no-untyped-def]
            return self._x

    times, positions = reach(layout(), "N", "A")
    off = predictor("fused", stop_weight=0.0)
    on = predictor("fused")
    assert isinstance(off, FusedPredictor) and isinstance(on, FusedPredictor)
    window = Counting(times, positions)
    for p, w in [(off, Exploding()), (on, window)]:
        teach(p, [("N", "A"), ("N", "B")])
        p.begin_reach("N", times[0], positions[0])
        for t, x in zip(times[1:], positions[1:], strict=True):
            p.update(float(t), x, w)  # type: ignore[arg-type]
    assert window.reads == 1


def test_only_fused_starts_reaches_inside_the_origin_and_depart_m_0_turns_it_off():
    # the tracker starts a reach at rest inside the origin only for a method that says so
    assert predictor("thesis").departure_m is None
    assert predictor("fused").departure_m == pytest.approx(0.04)
    assert predictor("fused", depart_m=0.06).departure_m == pytest.approx(0.06)
    assert predictor("fused", depart_m=0.0).departure_m is None


def test_demonstration_across_a_long_gap_has_no_nan():
    # the hand goes from one area to another across 5 s of lost samples: the Gaussian
    # smoothing weights of the points between underflow (σ = 0.05 s) and were 0/0
    before = np.linspace(0.0, 1.0, 30)
    after = np.linspace(6.0, 7.0, 30)
    times = np.concatenate([before, after])
    positions = np.concatenate(
        [
            np.column_stack([np.linspace(0.30, 0.32, 30), np.zeros(30), np.full(30, 0.8)]),
            np.column_stack([np.linspace(0.70, 0.72, 30), np.full(30, 0.3), np.full(30, 0.8)]),
        ]
    )
    demo = clean_demonstration(times, positions, points=24, window_s=0.15, outlier_m=0.1)
    assert demo is not None and np.all(np.isfinite(demo))
    # every point lies on the segment the hand is known to have covered
    assert np.all((demo[:, 0] >= 0.30 - 1e-9) & (demo[:, 0] <= 0.72 + 1e-9))


def test_fused_learns_a_reach_across_a_long_gap():
    p = predictor("fused")
    times = np.concatenate([np.linspace(0.0, 0.3, 10), np.linspace(5.0, 5.3, 10)])
    a, b = layout()["N"].center, layout()["A"].center
    positions = np.concatenate([np.tile(a, (10, 1)), np.tile(b, (10, 1))])
    assert p.learn("N", "A", times, positions) is True


def _with_dwell(times: np.ndarray, positions: np.ndarray, seconds: float):  # type: ignore[no-untyped-def]
    """The reach preceded by ``seconds`` of the hand resting at its start (a TTL window)."""
    n = int(seconds * 30)
    rest_t = times[0] - np.arange(n, 0, -1) / 30.0
    rest_p = np.tile(positions[0], (n, 1))
    return np.concatenate([rest_t, times]), np.concatenate([rest_p, positions])


def test_aligned_thesis_scores_only_the_reach_since_the_departure():
    aligned, thesis = predictor("thesis-aligned"), predictor("thesis")
    for p in (aligned, thesis):
        teach(p, [("N", "A"), ("N", "B")])
    times, positions = reach(layout(), "N", "A", noise_m=0.005, seed=8)
    dwell_t, dwell_p = _with_dwell(times, positions, 1.0)
    skip = len(dwell_t) - len(times)
    aligned.begin_reach("N", float(times[0]), positions[0])
    with_dwell = []
    for i in range(1, len(times)):
        window = Window(dwell_t[: skip + i + 1], dwell_p[: skip + i + 1])
        with_dwell.append(aligned.update(float(times[i]), positions[i], window))
    aligned.end_reach()
    # what the TTL window holds before the departure does not matter to it ...
    assert with_dwell == feed(aligned, "N", times, positions)
    # ... and on a window that starts at the departure it is the thesis method
    assert with_dwell == feed(thesis, "N", times, positions)


def test_aligned_thesis_is_a_registered_predictor_with_the_thesis_options():
    p = predictor("thesis-aligned", components=3)
    assert p.method == "thesis-aligned" and p.settings.components == 3
    with pytest.raises(PredictionOptionsError):
        predictor("thesis-aligned", margin=0.9)  # a fused option


@pytest.mark.parametrize("velocity", ["window", "kalman"])
def test_fused_names_the_target_with_an_eta_that_shrinks_as_the_hand_closes_in(velocity):
    p = predictor("fused", heading_velocity=velocity)
    teach(p, [("N", "A"), ("N", "B")])
    times, positions = reach(layout(), "N", "A", noise_m=0.003, seed=5)
    decisions = feed(p, "N", times, positions)
    named = [(t, d.eta_s) for t, d in zip(times[1:], decisions, strict=True) if d.target == "A"]
    assert named and all(d.eta_s is None for d in decisions if d.target is None)
    etas = [(t, eta) for t, eta in named if eta is not None and eta > 0.0]
    assert len(etas) >= 3
    # the estimate of the arrival time t + eta moves little once the hand is on its way
    arrivals = [t + eta for t, eta in etas[len(etas) // 2 :]]
    assert max(arrivals) - min(arrivals) < 0.5
    assert etas[-1][1] < etas[0][1]


def test_fused_gives_an_eta_to_any_area_the_hand_closes_in_on_not_only_the_named_one():
    """A dispatcher holding areas at pause_probability asks for each one's arrival."""
    p = predictor("fused")
    teach(p, [("N", "A"), ("N", "B")])
    assert p.eta_to("A") is None  # no reach
    times, positions = reach(layout(), "N", "A", noise_m=0.003, seed=5)
    p.begin_reach("N", float(times[0]), positions[0])
    to_a, to_b = [], []
    for i in range(1, len(times) - 3):
        window = Window(times[: i + 1], positions[: i + 1])
        p.update(float(times[i]), positions[i], window)
        to_a.append(p.eta_to("A"))
        to_b.append(p.eta_to("B"))
    closing = [eta for eta in to_a[len(to_a) // 2 :] if eta is not None]
    assert closing and closing[-1] < closing[0]  # A: shrinking as the hand gets there
    third = len(to_b) // 3
    assert all(eta is None for eta in to_b[third : 2 * third])  # B: the hand moves away
    assert p.eta_to("nowhere") is None
    p.end_reach()
    assert p.eta_to("A") is None


def test_the_quadratic_form_gives_each_components_log_density_and_keeps_padding_out():
    """The per-sample mixture densities are one matrix product against the sample's
    monomials: it must equal c_k - ½‖x·P_k - μ_k·P_k‖² for every component, far from
    and near the means, and a padded component (constant -inf) must stay -inf, not NaN."""
    from reachflow.prediction.fused import _quadratic_form, _quadratic_terms

    rng = np.random.default_rng(4)
    classes, components = 3, 4
    raw = rng.normal(0.0, 1.0, (classes, components, 3, 3))
    # upper-triangular Cholesky factors of precisions for 1-10 cm spreads
    precisions = np.triu(raw) + np.eye(3) * rng.uniform(10.0, 100.0, (classes, components, 1, 1))
    precisions[2, 3] = 0.0  # padding
    means = rng.uniform(-0.5, 1.0, (classes, components, 3))
    shifted = np.einsum("ckd,ckde->cke", means, precisions)
    constants = rng.normal(0.0, 3.0, (classes, components))
    constants[2, 3] = -np.inf
    form = _quadratic_form(_quadratic_terms(precisions), precisions, shifted, constants)
    for x in ([0.7, 0.1, 0.85], [2.0, -1.5, 0.0], means[1, 2]):
        x = np.asarray(x, dtype=float)
        monomials = np.array([*(x * x), x[0] * x[1], x[0] * x[2], x[1] * x[2], *x, 1.0])
        got = (form @ monomials).reshape(classes, components)
        y = np.einsum("d,ckde->cke", x, precisions) - shifted
        expected = constants - 0.5 * (y * y).sum(axis=2)
        assert got[2, 3] == -np.inf
        finite = np.isfinite(expected)
        np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-9, atol=1e-7)


CANDIDATE_ARRAYS = (
    "centres_xy", "class_target", "precisions", "quadratic_terms", "means", "progress",
    "starts", "constants",
)  # fmt: skip
SHAPE_ARRAYS = ("count", "lat_sum", "lat_sq", "h_sum", "h_sq", "lat_var", "h_var")


def same_candidates(kept, fresh) -> bool:  # type: ignore[no-untyped-def]
    """Bit for bit: every per-origin array, and the pooled shape's sums."""

    def equal(a, b) -> bool:  # type: ignore[no-untyped-def]
        return a is b is None or (a is not None and b is not None and np.array_equal(a, b))

    return (
        kept.targets == fresh.targets
        and kept.classes_of_target == fresh.classes_of_target
        and all(equal(getattr(kept, name), getattr(fresh, name)) for name in CANDIDATE_ARRAYS)
        and kept.shape.reaches == fresh.shape.reaches
        and all(equal(getattr(kept.shape, n), getattr(fresh.shape, n)) for n in SHAPE_ARRAYS)
    )


def test_fused_candidates_kept_across_refits_equal_a_fresh_build():
    p = predictor("fused", history=3, adapt_every=1)
    teach(p, [("N", "A"), ("N", "B"), ("A", "B"), ("N", "C"), ("B", "N")])
    areas = layout()
    for origin in ("N", "A", None):
        p.begin_reach(origin, 0.0, np.array(areas[origin or "N"].center))  # build, cache
    untouched = p._class_arrays[("N", "B")]
    for i in range(4):  # refits of N->A; from the third on the oldest reach is dropped
        times, positions = reach(areas, "N", "A", noise_m=0.005, seed=400 + i, lift_m=0.12)
        assert p.learn("N", "A", times, positions) is False
        fresh = FusedPredictor(p.library, areas, p.settings, seed=3)
        for origin in ("N", "A", None):
            assert same_candidates(p._candidates(origin), fresh._candidates(origin)), origin
    assert len(p.library.get("N", "A").demonstrations) == 3
    assert p._class_arrays[("N", "B")] is untouched  # a class not refitted is not re-derived


def test_fused_pools_a_planned_reach_before_its_fit_is_installed():
    p = predictor("fused", history=3, adapt_every=1)
    teach(p, [("N", "A"), ("A", "B")])
    areas = layout()
    before = p._candidates("A")
    times, positions = reach(areas, "N", "A", noise_m=0.005, seed=500)
    job = p.learning_job("N", "A", times, positions)  # planned; its fit still to run
    planned = p._candidates("A")
    assert planned.shape is not before.shape and planned.shape.reaches == 3
    assert planned.precisions is before.precisions  # the origin's classes did not change
    assert job.fit is not None
    p.library.put(job.fit())
    fresh = FusedPredictor(p.library, areas, p.settings, seed=3)
    for origin in ("N", "A"):
        assert same_candidates(p._candidates(origin), fresh._candidates(origin)), origin
    assert p._candidates("A").shape is planned.shape  # installing the fit changes nothing


def test_motion_filter_takes_a_hand_that_moved_on_during_a_dropout():
    """Beyond the guess's 0.15-s horizon the hand moves on unseen: found again 0.72 m on
    after 0.6 s (a long reach at 1.2 m/s) it is the hand, not an outlier."""
    f = MotionFilter(0.0, np.array([0.0, 0.0, 0.8]), window_s=0.15, outlier_m=0.1)
    for i in range(1, 6):
        assert f.accept(i / 30, 0.025 * i, 0.0, 0.8)  # 0.75 m/s
    assert f.accept(5 / 30 + 0.6, 0.125 + 0.72, 0.0, 0.8)


def test_fused_forgets_nothing_for_a_dropout():
    """Nothing is seen while the hand is lost, so nothing is forgotten for it: the next
    sample on the reach's path leaves the call surer than before the dropout, even where
    the operator's habit (six reaches to B, a strong prior) weighs against A. Fading the
    evidence by the gap's 0.6 s left the prior to undo the call (traced: qc-large with
    a Kinect-like sensor, a right call withdrawn 0.1 s before the hand arrived)."""
    p = predictor("fused", prior_weight=3.0, prior_cap=6.0)
    for i, target in enumerate(["A"] + ["B"] * 6):
        p.learn("N", target, *reach(layout(), "N", target, noise_m=0.005, seed=100 + i))
    times, positions = reach(layout(), "N", "A", noise_m=0.003, seed=11)
    p.begin_reach("N", float(times[0]), positions[0])
    for i in range(1, len(times)):
        before = p.update(float(times[i]), positions[i], Window(times[: i + 1], positions[: i + 1]))
        if before.target == "A":
            break
    after = p.update(float(times[i]) + 0.6, positions[i + 1], Window(times[:1], positions[:1]))
    assert after.target == "A"
    assert after.scores["A"] >= before.scores["A"]
