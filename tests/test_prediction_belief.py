"""The fused method weighs the task supervisor's belief of the next target.

A :class:`~reachflow.services.TargetBelief` (the quality-control task's: which slots
hold a product) says which areas the operator has a reason to reach for. An area it does
not expect loses at most ``belief_cap`` nats, in the decision and the probabilities, so
a right belief makes calls earlier and a wrong one delays the right call by a stated,
small margin instead of preventing it.
"""

from __future__ import annotations

import math

import numpy as np
from test_prediction_support import builtins, feed, layout, reach

from reachflow.prediction import make_predictor
from reachflow.workcell.model import PredictionConfig

HOST = builtins()
WRONG_BELIEF_MEDIAN_DELAY_S = 0.07
WRONG_BELIEF_DELAY_S = 0.27
"""The stated margin: a belief that says the true target is not expected (the whole cap,
2 nats, against it) delays the right call by a median of at most two samples and never
more than eight (0.27 s at 30 Hz, the transition prior's bound) on a 1-s reach. Why: the
heading and mixture evidence against the other candidate grow by about a nat per sample
once the hand heads for its target, so 2 nats cost one or two samples; measured 1-2, and
7 on the one reach whose plain call came at its second sample, before any evidence."""


class Belief:
    """A task's belief, fixed: weights per area."""

    def __init__(self, weights: dict[str, float]) -> None:
        self.weights = weights
        self.asked = 0

    def target_weights(self) -> dict[str, float]:
        self.asked += 1
        return dict(self.weights)


def predictor(belief: Belief | None = None, **options):  # type: ignore[no-untyped-def]
    p = make_predictor(HOST, PredictionConfig(method="fused", options=options), layout(), seed=3)
    areas = layout()
    for i, (o, t) in enumerate([("N", "A"), ("N", "B")]):
        times, positions = reach(areas, o, t, noise_m=0.005, seed=100 + i)
        assert p.learn(o, t, times, positions) is True
    p.use_belief(belief)
    return p


def first_named(decisions, times, target: str) -> float:  # type: ignore[no-untyped-def]
    """When ``target`` is first named (the decisions are for samples 1..)."""
    index = next(i for i, d in enumerate(decisions) if d.target == target)
    return float(times[index + 1] - times[0])


def test_the_belief_is_read_once_per_reach_and_an_expected_area_loses_nothing():
    belief = Belief({"A": 1.0, "B": 0.0})
    # the transition prior off: before the hand moves, the belief alone speaks
    p = predictor(belief, belief_cap=2.0, novel_targets=False, prior_weight=0.0)
    times, positions = reach(layout(), "N", "A", noise_m=0.0)
    p.begin_reach("N", float(times[0]), positions[0])
    assert belief.asked == 1
    assert p._belief == [0.0, -2.0]  # A expected, B the whole cap
    first = p.update(float(times[0]) + 1e-3, positions[0], None)
    p.update(float(times[1]), positions[1], None)
    assert belief.asked == 1
    # before the hand moves only the belief speaks: the softmax of (0, -2)
    assert math.isclose(first.scores["A"], 1 / (1 + math.exp(-2.0)), rel_tol=1e-9)
    assert first.target is None  # below the margin: the belief alone names nothing


def test_a_right_belief_makes_the_call_earlier():
    earlier = []
    for seed in range(6):
        times, positions = reach(layout(), "N", "A", noise_m=0.005, seed=seed)
        plain = first_named(feed(predictor(), "N", times, positions), times, "A")
        believed = first_named(
            feed(predictor(Belief({"A": 1.0, "B": 0.0, "C": 0.0})), "N", times, positions),
            times,
            "A",
        )
        assert believed <= plain
        earlier.append(plain - believed)
    assert max(earlier) > 0.0  # on some reach it made a difference


def test_a_wrong_belief_delays_the_right_call_by_a_stated_small_margin():
    """The operator reaches for B, which the task believes empty (it moved a product by
    hand): the right call is still made, at most WRONG_BELIEF_DELAY_S later, never A."""
    delays = []
    for seed in range(8, 16):
        times, positions = reach(layout(), "N", "B", noise_m=0.005, seed=seed)
        plain = feed(predictor(), "N", times, positions)
        wrong = feed(predictor(Belief({"A": 1.0, "B": 0.0})), "N", times, positions)
        assert all(d.target in (None, "B") for d in wrong)
        delays.append(first_named(wrong, times, "B") - first_named(plain, times, "B"))
    assert min(delays) >= 0.0
    assert float(np.median(delays)) <= WRONG_BELIEF_MEDIAN_DELAY_S
    assert max(delays) <= WRONG_BELIEF_DELAY_S


def test_without_a_cap_or_with_every_area_expected_the_belief_changes_nothing():
    times, positions = reach(layout(), "N", "A", noise_m=0.005, seed=3)
    plain = feed(predictor(), "N", times, positions)
    for p in (
        predictor(Belief({"A": 1.0, "B": 0.0}), belief_cap=0.0),
        predictor(Belief({"A": 1.0, "B": 1.0})),  # and C not named: neutral
    ):
        same = feed(p, "N", times, positions)
        assert p._belief is None
        assert [(d.target, d.scores) for d in same] == [(d.target, d.scores) for d in plain]


def test_a_third_party_belief_with_odd_weights_is_clamped_not_trusted():
    belief = Belief({"A": float("nan"), "B": -3.0, "C": 7.0})
    p = predictor(belief, belief_cap=1.5)
    times, positions = reach(layout(), "N", "A", noise_m=0.0)
    p.begin_reach("N", float(times[0]), positions[0])
    by_target = dict(zip(p._cand.targets, p._belief, strict=True))
    assert by_target == {"A": -1.5, "B": -1.5, "C": 0.0}
    decisions = feed(p, "N", times, positions)
    assert all(math.isfinite(v) for d in decisions for v in d.scores.values())
