"""The continuity gate: runs of samples that jump off the hand's track are held back.

The tracks are what a 30 Hz wrist track looks like (a minimum-jerk reach, a few mm of
jitter) with the gross errors the real camera data shows (docs/sensor-noise.md): runs
of a few frames that keep one offset and so move with the hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from reachflow.continuity import ContinuityGate
from reachflow.workcell.model import TrackingConfig
from tests.test_tracker import ScriptedPredictor, make, of

RATE_HZ = 30.0


def gate() -> ContinuityGate:
    return ContinuityGate(jump_m=TrackingConfig().jump_m, hold_s=TrackingConfig().jump_hold_s)


def reach_track(seconds: float = 3.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A hand resting 1 s, reaching 40 cm in 0.6 s (peak 1.25 m/s), resting again;
    3 mm jitter per axis."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, 1.0 / RATE_HZ)
    s = np.clip((t - 1.0) / 0.6, 0.0, 1.0)
    progress = 10 * s**3 - 15 * s**4 + 6 * s**5
    positions = np.zeros((len(t), 3))
    positions[:, 0] = 0.4 * progress
    positions[:, 2] = 0.8
    return t, positions + rng.normal(scale=0.003, size=positions.shape)


def accepted(g: ContinuityGate, t: np.ndarray, positions: np.ndarray) -> np.ndarray:
    pairs = zip(t.tolist(), positions.tolist(), strict=True)
    return np.array([g.accept(ti, (p[0], p[1], p[2])) for ti, p in pairs])


@pytest.mark.parametrize("seed", range(5))
def test_a_real_reach_with_jitter_is_never_held_back(seed):
    t, positions = reach_track(seed=seed)
    assert accepted(gate(), t, positions).all()


# at rest, setting off, at its fastest, arriving
@pytest.mark.parametrize("start_s", [0.5, 1.05, 1.3, 1.55])
def test_a_run_moving_with_the_hand_is_held_back_and_dropped(start_s):
    t, positions = reach_track()
    run = np.zeros(len(t), dtype=bool)
    first = round(start_s * RATE_HZ)
    run[first : first + 5] = True
    positions[run] += (0.0, 0.2, 0.0)  # the keypoint on the wrong limb, 20 cm sideways
    g = gate()
    taken = accepted(g, t, positions)
    assert not taken[run].any()
    assert taken[~run].all()
    assert g.held_back == run.sum() == 5


def test_single_depth_spikes_are_dropped():
    t, positions = reach_track()
    spikes = np.zeros(len(t), dtype=bool)
    spikes[[10, 34, 40, 47, 80]] = True
    positions[spikes] += (0.0, 0.0, -0.5)
    taken = accepted(gate(), t, positions)
    assert not taken[spikes].any() and taken[~spikes].all()


def test_a_jump_that_lasts_is_the_hand_after_all():
    """The track was the error (or the hand is found elsewhere): after hold_s the gate
    moves to the new segment and follows it; a return to the old place is then a jump."""
    t, positions = reach_track()
    positions[t >= 2.0] += (0.0, 0.25, 0.0)
    g = gate()
    taken = accepted(g, t, positions)
    held = (t >= 2.0) & (t < 2.0 + 0.5 - 1e-9)
    assert not taken[held].any()
    assert taken[t >= 2.5 - 1e-9].all()
    assert g.held_back == 0  # nothing was dropped: the held samples were the hand


def test_the_hand_found_again_after_a_dropout_far_away_is_taken():
    """A gap widens the bound by the hand's speed: 0.4 s without samples, and a hand
    30 cm from where it was lost, is a hand that moved while unseen."""
    g = gate()
    for i in range(10):
        assert g.accept(i / RATE_HZ, (0.0, 0.0, 0.8))
    assert g.accept(9 / RATE_HZ + 0.4, (0.3, 0.0, 0.8))


def test_a_return_closer_to_the_track_than_to_the_run_ends_the_run():
    """An offset just beyond one frame's bound (11 cm, against some 8 cm at 30 Hz once the
    gate knows the track is steady): from the run's second sample on the track's bound
    has grown past it, so each sample lies within reach of both the run and the track;
    the closer one decides."""
    g = gate()
    t = np.arange(0.0, 3.0, 1.0 / RATE_HZ)
    offset = (t >= 2.0) & (t < 2.1)
    xs = [(0.11 if o else 0.0, 0.0, 0.8) for o in offset]
    taken = [g.accept(float(ti), p) for ti, p in zip(t, xs, strict=True)]
    assert [not k for k in taken] == list(offset)


def test_a_noisy_sensor_widens_the_bound():
    """A camera with 1.5 cm of white jitter per axis (the thesis' Kinect): its scatter is
    never a jump, while a 40 cm depth spike still is."""
    rng = np.random.default_rng(3)
    g = gate()
    t = np.arange(0.0, 20.0, 1.0 / RATE_HZ)
    still = np.tile([0.0, 0.0, 0.8], (len(t), 1))
    noisy = still + rng.normal(scale=0.015, size=still.shape)
    assert accepted(g, t, noisy).all()
    assert not g.accept(20.0, (0.0, 0.0, 1.2))


# -- in the tracker ---------------------------------------------------------------

DEFAULT_JUMP_M = TrackingConfig().jump_m


def test_a_run_out_of_the_rest_area_starts_no_reach():
    """The case traced on table-7: a run of samples off the hand while it rests used to
    take the hand out of its area, start a reach and name a target at 0.99."""
    predictor = ScriptedPredictor()
    _, feed, events, _ = make(predictor, jump_m=DEFAULT_JUMP_M)
    for i in range(60):
        t = i / RATE_HZ
        y = 0.15 if 30 <= i < 35 else 0.0  # 15 cm sideways for five frames
        feed(t, (0.0, y, 0.8))
    assert [e["area"] for e in of(events, "area")] == ["A"]
    assert not [c for c in predictor.calls if c[0] == "begin"]
    assert of(events, "hand")[30]["position"] == [0.0, 0.15, 0.8]  # the log keeps it


def test_the_gate_is_off_with_jump_m_zero():
    predictor = ScriptedPredictor()
    _, feed, events, _ = make(predictor, jump_m=0.0)
    for i in range(60):
        feed(i / RATE_HZ, (0.0, 0.15 if 30 <= i < 35 else 0.0, 0.8))
    assert [e["area"] for e in of(events, "area")] == ["A", None, "A"]


def test_the_summary_counts_the_dropped_samples():
    tracker, feed, _, _ = make(ScriptedPredictor(), jump_m=DEFAULT_JUMP_M)
    for i in range(60):
        feed(i / RATE_HZ, (0.0, 0.15 if 30 <= i < 35 else 0.0, 0.8))
    assert tracker.figures() == {"jumped_samples": 5}

