"""The fused method's transition prior and calibrated probabilities, on clean reaches.

The prior is learnt from the motions the operator completed (what followed each origin)
and enters the calibrated ``probabilities`` a dispatcher thresholds; with
``prior_decides`` also the margin decision, where its log-odds are capped below the
margin's so that it never names an area on its own. A wrong prior costs a stated, small
margin against no prior.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_prediction_support import builtins, feed, layout, reach

from reachflow.prediction import make_predictor
from reachflow.workcell.model import PredictionConfig

HOST = builtins()
WRONG_PRIOR_DELAY_SAMPLES = 8
"""The stated margin: a prior that points the other way delays the right call by a median
of at most WRONG_PRIOR_MEDIAN_DELAY samples and at most this many (0.27 s at 30 Hz) of a
1-s reach (measured with the window velocity: median 1, at most 7, on the one reach whose
plain call came unusually early, at its second sample; with the estimator's velocity, the
default since, median 1.5 and at most 3: the plain call comes earlier) ..."""
WRONG_PRIOR_MEDIAN_DELAY = 2
WRONG_PRIOR_EXTRA_WRONG = 2
"""... and makes a wrong call on at most this many of twelve noisy reaches (the prior
lowers the margin for its favourite to sigmoid(logit(margin) - prior_cap), 0.67 here)."""


def predictor(**options):  # type: ignore[no-untyped-def]
    p = make_predictor(HOST, PredictionConfig(method="fused", options=options), layout(), seed=3)
    areas = layout()
    for i, (o, t) in enumerate([("N", "A"), ("N", "B")]):
        times, positions = reach(areas, o, t, noise_m=0.005, seed=100 + i)
        assert p.learn(o, t, times, positions) is True
    return p


def operator_habit(p, target: str, times: int) -> None:  # type: ignore[no-untyped-def]
    """The operator went N -> ``target`` ``times`` more times (planned, never fitted)."""
    areas = layout()
    for i in range(times):
        t, x = reach(areas, "N", target, noise_m=0.005, seed=300 + i)
        p.learning_job("N", target, t, x)





def first_named(decisions, target: str) -> int:  # type: ignore[no-untyped-def]
    return next(i for i, d in enumerate(decisions) if d.target == target)


def test_the_prior_favours_what_usually_follows_but_alone_names_nothing():
    # the two learnt targets only (no unlearnt C), so the prior's arithmetic is exact
    p = predictor(prior_weight=2.0, prior_cap=2.0, prior_decides=True, novel_targets=False)
    operator_habit(p, "A", 30)
    times, positions = reach(layout(), "N", "A", noise_m=0.0)
    p.begin_reach("N", float(times[0]), positions[0])
    # the hand has not moved: only the prior speaks, capped below the margin's log-odds
    first = p.update(float(times[0]) + 1e-3, positions[0], None)
    assert first.target is None
    assert first.scores["A"] == pytest.approx(1 / (1 + math.exp(-2.0)), abs=1e-6)
    assert first.scores["A"] < p.settings.margin


def test_by_default_the_prior_enters_the_decision_and_the_probabilities_alike():
    times, positions = reach(layout(), "N", "A", noise_m=0.005, seed=7)
    p = predictor(novel_targets=False)  # A and B only: the arithmetic below is exact
    operator_habit(p, "A", 30)
    p.begin_reach("N", float(times[0]), positions[0])
    first = p.update(float(times[0]) + 1e-3, positions[0], None)
    prior_only = 1 / (1 + math.exp(-p.settings.prior_cap))  # no evidence yet
    assert first.scores["A"] == pytest.approx(prior_only, abs=1e-6)
    assert first.probabilities["A"] == pytest.approx(prior_only, abs=1e-6)
    assert first.target is None  # capped below the margin: the prior alone names nothing


def test_with_prior_decides_off_the_prior_moves_the_probabilities_not_the_decision():
    times, positions = reach(layout(), "N", "A", noise_m=0.005, seed=7)
    plain = predictor(novel_targets=False, prior_weight=0.0)  # A and B only: exact
    operator_habit(plain, "A", 30)
    p = predictor(prior_weight=1.0, prior_cap=1.5, prior_decides=False, novel_targets=False)
    operator_habit(p, "A", 30)
    p.begin_reach("N", float(times[0]), positions[0])
    first = p.update(float(times[0]) + 1e-3, positions[0], None)
    assert first.scores["A"] == pytest.approx(0.5)  # no evidence yet
    assert first.probabilities["A"] == pytest.approx(1 / (1 + math.exp(-1.5)), abs=1e-6)
    with_prior = feed(p, "N", times, positions)
    without = feed(plain, "N", times, positions)
    assert [d.target for d in with_prior] == [d.target for d in without]
    assert all(d.probabilities["A"] >= d.scores["A"] - 1e-12 for d in with_prior)


def test_the_prior_forgets_a_habit_the_operator_gave_up():
    p = predictor(prior_weight=1.0, prior_cap=10.0)
    operator_habit(p, "A", 30)
    p.begin_reach("N", 0.0, np.array([0.36, 0.0, 0.8]))
    assert p._prior[0] == 0.0 and p._prior[1] < -2.0  # A, B: A by far
    operator_habit(p, "B", 10)
    p.begin_reach("N", 0.0, np.array([0.36, 0.0, 0.8]))
    # ten reaches to B outvote thirty to A (without forgetting: 31/11, A still ahead)
    assert p._prior[1] == 0.0 and p._prior[0] < -0.4


def test_a_right_prior_makes_the_call_earlier():
    times, positions = reach(layout(), "N", "A", noise_m=0.005, seed=7)
    plain = predictor(prior_weight=0.0)
    operator_habit(plain, "A", 30)  # same library history, prior off
    with_prior = predictor(prior_weight=2.0, prior_cap=2.0, prior_decides=True)
    operator_habit(with_prior, "A", 30)
    early = first_named(feed(with_prior, "N", times, positions), "A")
    late = first_named(feed(plain, "N", times, positions), "A")
    assert early < late


def gated(decisions, positions, gate_m: float = 0.02):  # type: ignore[no-untyped-def]
    """The targets the tracker would emit: nothing until the hand is ``gate_m`` from the
    reach's start (MIN_DIST)."""
    moved = np.linalg.norm(positions - positions[0], axis=1)[1:] >= gate_m
    open_ = np.maximum.accumulate(moved)
    return [d.target if o else None for d, o in zip(decisions, open_, strict=True)]


def test_a_wrong_prior_in_the_decision_costs_a_stated_small_margin_against_no_prior():
    """Twelve noisy reaches to B by an operator whose last 30 reaches from N went to A.

    Stated margin (WRONG_PRIOR_*): at most two reaches with a wrong call more than
    without the prior (none without), the right call always made, a median delay of at
    most two samples and never more than eight (0.27 s at 30 Hz)."""
    wrong_calls, delays = 0, []
    for seed in range(8, 20):
        times, positions = reach(layout(), "N", "B", noise_m=0.005, seed=seed)
        plain = predictor(prior_weight=0.0)  # prior off
        operator_habit(plain, "A", 30)
        habit = predictor(prior_weight=2.0, prior_cap=1.5, prior_decides=True)
        operator_habit(habit, "A", 30)
        without = gated(feed(plain, "N", times, positions), positions)
        with_ = gated(feed(habit, "N", times, positions), positions)
        assert "A" not in without and without[-1] == "B"
        assert with_[-1] == "B"
        wrong_calls += "A" in with_
        delays.append(with_.index("B") - without.index("B"))
    assert wrong_calls <= WRONG_PRIOR_EXTRA_WRONG
    assert min(delays) >= 0
    assert float(np.median(delays)) <= WRONG_PRIOR_MEDIAN_DELAY
    assert max(delays) <= WRONG_PRIOR_DELAY_SAMPLES


def test_without_a_weight_there_is_no_prior():
    p = predictor(prior_weight=0.0)
    operator_habit(p, "A", 30)
    p.begin_reach("N", 0.0, np.array([0.36, 0.0, 0.8]))
    assert p._prior is None


def test_temperature_softens_the_calibrated_probabilities_and_keeps_their_order():
    times, positions = reach(layout(), "N", "A", noise_m=0.005, seed=9)
    # two candidates: a softened favourite stays at or above one half
    sharp = feed(predictor(prior_weight=0.0, novel_targets=False), "N", times, positions)
    soft = feed(predictor(prior_weight=0.0, temperature=3.0, novel_targets=False), "N",
                times, positions)
    for s, c in zip(sharp, soft, strict=True):
        assert s.probabilities == s.scores  # temperature 1: the scores
        assert c.scores == pytest.approx(s.scores)  # decisions do not change
        assert sum(c.probabilities.values()) == pytest.approx(1.0)
        if s.scores["A"] > 0.5:
            assert 0.5 <= c.probabilities["A"] <= s.scores["A"] + 1e-12


def test_a_wrong_prior_in_the_probabilities_costs_a_stated_small_margin_at_a_threshold():
    """The same twelve reaches against the habit, seen by a dispatcher that holds an area
    while its probability is at least 0.85 (``reactions.pause_probability``), past the
    2-cm gate. Stated margin: the habitual area A is held on at most one reach, for at
    most two samples; the hold on B comes a median of at most two samples later than
    without the prior, never more than eight."""
    threshold, false_holds, delays = 0.85, [], []
    for seed in range(8, 20):
        times, positions = reach(layout(), "N", "B", noise_m=0.005, seed=seed)
        open_ = np.maximum.accumulate(np.linalg.norm(positions - positions[0], axis=1)[1:] >= 0.02)
        first_b = []
        for weight in (0.0, 1.0):
            p = predictor(prior_weight=weight, prior_cap=1.5)
            operator_habit(p, "A", 30)
            seen = [d.probabilities for d, o in zip(feed(p, "N", times, positions), open_,
                                                    strict=True) if o]
            held_a = sum(q["A"] >= threshold for q in seen)
            if weight:
                false_holds.append(held_a)
            else:
                assert held_a == 0
            first_b.append(next(i for i, q in enumerate(seen) if q["B"] >= threshold))
        delays.append(first_b[1] - first_b[0])
    assert sum(n > 0 for n in false_holds) <= 1 and max(false_holds) <= 2
    assert min(delays) >= 0 and float(np.median(delays)) <= 2 and max(delays) <= 8
