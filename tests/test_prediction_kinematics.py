"""Kinematic (stop-point) evidence: prediction/kinematics.py."""

from __future__ import annotations

import numpy as np
import pytest

from reachflow.prediction.kinematics import (
    MIN_BRAKE_MPS2,
    SETTLED_ACCEL_SD,
    StopScorer,
    braking_remaining,
    minimum_jerk_remaining,
)

RATE_HZ = 30.0


def minimum_jerk(length: float, duration: float, tau: float) -> tuple[float, float, float]:
    """Distance, speed and acceleration of a minimum-jerk reach at phase ``tau``."""
    p = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    dp = 30 * tau**2 - 60 * tau**3 + 30 * tau**4
    ddp = 60 * tau - 180 * tau**2 + 120 * tau**3
    return length * p, length * dp / duration, length * ddp / duration**2


@pytest.mark.parametrize("tau", [0.55, 0.6, 0.7, 0.8, 0.9])
def test_minimum_jerk_inversion_finds_the_end_without_knowing_the_duration(tau):
    for length, duration in [(0.04, 0.8), (0.3, 1.2)]:
        covered, speed, accel = minimum_jerk(length, duration, tau)
        remaining = minimum_jerk_remaining(covered, speed, accel)
        assert remaining == pytest.approx(length - covered, abs=0.01 * length)


def test_constant_braking_overshoots_early_in_the_braking_phase():
    covered, speed, accel = minimum_jerk(0.3, 1.0, 0.6)
    assert covered + braking_remaining(speed, -accel) > 1.15 * 0.3


class Window:
    def __init__(self, times, positions):
        self._t, self._p = np.asarray(times), np.asarray(positions)

    def times(self):
        return self._t

    def positions(self):
        return self._p


def reach_samples(length: float, duration: float = 0.8, rest_s: float = 0.6):
    """A minimum-jerk reach along +x from the origin, 30 Hz, after a rest; 1 mm jitter."""
    rng = np.random.default_rng(3)
    times = np.arange(-rest_s, duration + 1e-9, 1.0 / RATE_HZ)
    tau = np.clip(times / duration, 0.0, 1.0)
    x = length * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    positions = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    positions += rng.normal(0.0, 0.001, positions.shape)
    return times, positions


def scorer_for(centres: list[float]) -> StopScorer:
    """A scorer for a reach from the origin to areas of 1.5 cm radius on the x axis."""
    return StopScorer(
        np.zeros(3),
        np.array([[c, 0.0] for c in centres]),
        [0.015] * len(centres),
        jitter_m=0.004,
        jerk_mps3=5.0,
    )


def run_reach(length: float, centres: list[float]):
    """The scorer over one reach; per sample (phase, summed capped evidence, evidence)."""
    times, positions = reach_samples(length)
    scorer = scorer_for(centres)
    total = np.zeros(len(centres))
    out = []
    first = int(np.searchsorted(times, 0.0))
    for i in range(first, len(times)):
        window = Window(times[: i + 1], positions[: i + 1])
        evidence = scorer(float(times[i]), positions[i], window, 4.0)
        if evidence is not None:
            total += evidence
        out.append((times[i] / 0.8, total.copy(), evidence))
    return out


def test_the_estimator_is_warmed_on_the_window_before_the_reach():
    # at the first sample of the reach the scorer's estimator has already settled on
    # the rest before it: no spurious braking from a filter catching up
    times, positions = reach_samples(0.2)
    first = int(np.searchsorted(times, 0.0))
    scorer = scorer_for([0.2])
    window = Window(times[: first + 1], positions[: first + 1])
    scorer(float(times[first]), positions[first], window, 4.0)
    assert scorer.state.spreads[1] < SETTLED_ACCEL_SD


def test_the_predicted_stop_lands_near_the_end_before_the_end():
    length = 0.2
    times, positions = reach_samples(length)
    scorer = scorer_for([length])
    first = int(np.searchsorted(times, 0.0))
    stops = []
    for i in range(first, len(times)):
        scorer(float(times[i]), positions[i], Window(times[: i + 1], positions[: i + 1]), 4.0)
        (x, _), (vx, _), (ax, _) = scorer.state.horizontal
        tau = times[i] / 0.8
        if 0.65 <= tau <= 0.9 and ax < -MIN_BRAKE_MPS2 and vx > 0:
            stops.append(x + minimum_jerk_remaining(x, vx, ax))
    assert stops, "the hand never read as braking"
    assert np.median(stops) == pytest.approx(length, abs=0.25 * length)


def test_evidence_favours_the_near_target_on_a_short_reach_and_the_far_one_on_a_long():
    centres = [0.1, 0.3]  # collinear: the far target lies behind the near one
    short = run_reach(0.1, centres)
    near_total = short[-1][1]
    assert near_total[0] > near_total[1]
    long = run_reach(0.3, centres)
    # before the hand gets to the near target's centre (a third of the way: phase 0.42)
    # the long reach is still speeding up: no evidence either way; by its end, far wins
    early = [total for phase, total, _ in long if phase < 0.42]
    assert all(abs(t[0] - t[1]) < 1e-9 for t in early)
    assert long[-1][1][1] > long[-1][1][0]


def test_no_evidence_while_the_hand_speeds_up():
    for phase, _, evidence in run_reach(0.3, [0.1, 0.3]):
        if phase < 0.4:
            assert evidence is None


def test_a_hand_stopping_near_its_start_favours_no_area():
    # a 3-cm twitch (a departure called off) stops far from both areas: the "stays"
    # hypothesis is the best, both areas get the same floored deficit, no preference
    out = run_reach(0.03, [0.3, 0.5])
    total = out[-1][1]
    assert any(evidence is not None for _, _, evidence in out)
    assert total[0] == pytest.approx(total[1])
