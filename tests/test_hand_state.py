"""The hand-state estimator on synthetic tracks whose truth is known."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from reachflow.prediction.fused import _least_squares_velocity
from reachflow.prediction.handstate import HandState

RATE = 30.0
REST_S = 1.0
REACH_S = 0.8
DISTANCE = np.array([0.4, 0.2, 0.0])


def truth(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rest at the origin for REST_S, then a minimum-jerk reach of REACH_S: (pos, vel)."""
    s = np.clip((t - REST_S) / REACH_S, 0.0, 1.0)
    g = s**3 * (10 - 15 * s + 6 * s * s)
    dg = (30 * s**2 - 60 * s**3 + 30 * s**4) / REACH_S
    dg[(t < REST_S) | (t > REST_S + REACH_S)] = 0.0
    start = np.array([0.3, 0.0, 0.8])
    return start + np.outer(g, DISTANCE), np.outer(dg, DISTANCE)


def track(seed: int = 0, jitter: float = 0.003):  # type: ignore[no-untyped-def]
    t = np.arange(0.0, REST_S + REACH_S + 0.5, 1 / RATE)
    p, v = truth(t)
    return t, p + np.random.default_rng(seed).normal(0, jitter, p.shape), p, v


def run(t, x):  # type: ignore[no-untyped-def]
    f = HandState(jitter_m=0.003)
    velocities, onsets = [], []
    for ti, xi in zip(t, x, strict=True):
        f.update(ti, xi)
        velocities.append(f.velocity.copy())
        onsets.append(f.onset_t)
    return f, np.array(velocities), onsets


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_velocity_lags_less_than_a_window_least_squares_line(seed):
    t, x, _, v = track(seed)
    _, kalman, _ = run(t, x)
    recent: deque = deque()
    window = []
    for ti, xi in zip(t, x, strict=True):
        recent.append((ti, *xi))
        while len(recent) > 2 and recent[0][0] < ti - 0.15:
            recent.popleft()
        window.append(_least_squares_velocity(recent) or (0.0, 0.0, 0.0))
    window = np.array(window)
    speeding_up = (t > REST_S) & (t < REST_S + REACH_S / 2)
    err_k = np.linalg.norm(kalman - v, axis=1)[speeding_up]
    err_w = np.linalg.norm(window - v, axis=1)[speeding_up]
    assert np.sqrt(np.mean(err_k**2)) < 0.8 * np.sqrt(np.mean(err_w**2))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_onset_is_found_near_the_true_start_before_the_hand_is_3_cm_out(seed):
    t, x, p, _ = track(seed)
    _, _, onsets = run(t, x)
    first = next(i for i, o in enumerate(onsets) if o is not None)
    assert abs(onsets[first] - REST_S) <= 0.12
    assert np.linalg.norm(p[first] - p[0]) < 0.03
    assert all(o is None for o in onsets[: int(0.9 * REST_S * RATE)])  # not at rest


def test_without_onset_tracking_the_estimate_is_the_same_and_no_onset_is_reported():
    # the predictor's estimator skips onset detection (the tracker has its own): the
    # state must not depend on it, bit for bit, and no onset may be claimed
    t, x, _, _ = track(1)
    tracking, plain = HandState(jitter_m=0.003), HandState(jitter_m=0.003, track_onset=False)
    onsets_seen = 0
    for ti, xi in zip(t, x, strict=True):
        tracking.update(ti, xi)
        plain.update(ti, tuple(xi.tolist()))  # plain floats, as the predictor passes them
        assert plain.horizontal == tracking.horizontal and plain.spreads == tracking.spreads
        assert plain.onset_t is None
        onsets_seen += tracking.onset_t is not None
    assert onsets_seen > 0  # the tracking one did see the reach set off


def test_a_gross_error_is_gated_out_and_a_real_jump_is_followed():
    t, x, _, _ = track(0)
    f = HandState(jitter_m=0.003)
    for ti, xi in zip(t[:40], x[:40], strict=True):
        f.update(ti, xi)
    before = f.position.copy()
    assert f.update(t[40], x[40] + [0.0, 0.3, 0.0]) is False
    assert np.linalg.norm(f.position - before) < 0.01
    # the hand really is 30 cm away now: a run of two is still gated out, then it is
    # followed (the prediction's uncertainty grows with the gap, or reset_after resets)
    taken = [f.update(t[41 + i], x[41 + i] + [0.0, 0.3, 0.0]) for i in range(6)]
    assert taken[:2] == [False, False] and taken[-1]
    assert np.linalg.norm(f.position - (x[46] + [0.0, 0.3, 0.0])) < 0.02


def test_time_to_reach_at_constant_velocity():
    f = HandState(jitter_m=0.001)
    for i in range(30):
        f.update(i / RATE, np.array([0.3 + 0.5 * i / RATE, 0.0, 0.8]))
    x_now = 0.3 + 0.5 * 29 / RATE
    eta = f.time_to_reach(np.array([1.0, 0.0, 0.8]), 0.05)
    assert eta == pytest.approx((1.0 - 0.05 - x_now) / 0.5, rel=0.02)
    assert f.time_to_reach(np.array([-1.0, 0.0, 0.8]), 0.05) is None  # moving away
    assert f.time_to_reach(np.array([x_now, 0.01, 0.8]), 0.05) == 0.0
