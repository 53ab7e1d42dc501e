"""Kinematic evidence: where the hand is going to stop.

Why: position and heading cannot tell a reach to a near area from one to a far area in
the same direction (on the real right wrist, ``spot1`` lies on the way from
``assembly`` to ``rest``) until the hand is past the near one. The hand's speed profile
can: human reaches are close to minimum-jerk, so a reach to a near target reaches a
lower peak speed and starts braking earlier than one to a far target.

The stop point: with speed v and deceleration b along the heading, a constant
deceleration stops the hand after d = v² / (2b) (``braking_remaining``). Under a
minimum-jerk profile the deceleration is not constant (it grows, then fades to zero at
the end), so v²/2b overshoots early in the braking phase (by 20 % of the reach at 60 %
of its duration); ``minimum_jerk_remaining`` inverts the profile instead: for a
minimum-jerk reach of length D and duration T the ratio s·a / v² (s the distance covered
from the reach's start) depends on the phase alone (D and T cancel), so s, v and a give
the phase, and the phase gives D. It is used only while the hand brakes: the same
inversion while it speeds up gave wrong calls on every synthetic layout (18-28 % on the
quality-control triangle), because a small error in a noisy acceleration moves the
predicted length a lot early in a reach.

Evidence per candidate area: -(e / σ)² / 2, e the difference between the predicted
remaining distance and the area's centre's distance ahead along the heading (the lateral
miss is the heading evidence's business), σ = the area's radius (the hand stops anywhere
in it) plus ``STOP_RELATIVE_ERROR`` of the predicted remaining distance. Each area's
deficit is taken to the best of the areas and of one more hypothesis, "the hand stops
where the reach started" (a departure called off, a hand settling back): the origin is
no candidate, and without it a hand braking near its start would favour whichever
candidate lies nearest (measured: one to two more stray stops per synthetic layout).

The velocity and acceleration come from a hand-state estimator of its own
(handstate.py), warmed on the tracker's window before the reach began: the predictor's
own estimator starts at the reach's start at rest, and in its first samples (about six
at 30 Hz) it is still catching up with a hand that is already moving, which reads as
braking. On short reaches those first samples are all there is. Until the estimator's
acceleration has settled (its std below ``SETTLED_ACCEL_SD``) it gives no evidence.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from reachflow.prediction.base import SampleWindow
from reachflow.prediction.handstate import HandState

STOP_RELATIVE_ERROR = 0.5
"""σ of the predicted remaining distance, as a share of it: the estimator's deceleration
is noisy (30-Hz pose jitter), and a real reach is only roughly minimum-jerk."""
MIN_SPEED_MPS = 0.03
"""Below this the hand is (nearly) still: its direction is jitter, no stop point."""
MIN_BRAKE_MPS2 = 0.05
"""Below this deceleration the hand is cruising, not braking: no stop point."""
SETTLED_ACCEL_SD = 2.0
"""The estimator's acceleration std (m/s²) at which it has settled (1.5 in steady state
at 30 Hz and 10 Hz with the default noise and jerk; 5 when it starts)."""
WARM_S = 0.5
"""Seconds of the window before the reach that warm the estimator: more than it needs
to settle (0.2 s), less than a dwell."""


def _mj(tau: float) -> tuple[float, float, float]:
    """Minimum-jerk progress, speed and acceleration at phase ``tau`` (unit reach)."""
    t2 = tau * tau
    t3 = t2 * tau
    return (
        10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2,
        30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2,
        60.0 * tau - 180.0 * t2 + 120.0 * t3,
    )


_PHASES = [0.02 + 0.96 * i / 400 for i in range(401)]
_RATIOS = []  # -s·a/v², increasing with the phase (2/3 at the start, -inf at the end)
for _tau in _PHASES:
    _p, _dp, _ddp = _mj(_tau)
    _RATIOS.append(-_p * _ddp / (_dp * _dp))
_PROGRESS = [_mj(tau)[0] for tau in _PHASES]


def braking_remaining(speed: float, brake: float) -> float:
    """Distance to stop at constant deceleration ``brake`` (> 0) from ``speed``."""
    return speed * speed / (2.0 * brake)


def minimum_jerk_remaining(covered: float, speed: float, accel: float) -> float:
    """Distance still to go on a minimum-jerk reach that has covered ``covered`` metres
    and moves at ``speed`` with acceleration ``accel`` along its path (< 0: braking).

    s·a/v² = p(τ)p''(τ)/p'(τ)² is a function of the phase τ alone, so the observed ratio
    gives τ and the reach's length D = s / p(τ). A hand accelerating harder than any
    phase explains (ratio above 2/3) is at its start: clamped to the earliest phase.
    """
    ratio = -covered * accel / (speed * speed)
    i = min(bisect.bisect_left(_RATIOS, ratio), len(_RATIOS) - 1)
    return covered * (1.0 / _PROGRESS[i] - 1.0)


class StopScorer:
    """Per-sample stop-point evidence for one reach: a Kalman update and a few float
    operations per candidate area."""

    def __init__(
        self,
        start: np.ndarray,
        centres_xy: np.ndarray,
        radii: list[float],
        *,
        jitter_m: float,
        jerk_mps3: float,
    ) -> None:
        self.start = (float(start[0]), float(start[1]))
        self.centres = [(float(c[0]), float(c[1])) for c in centres_xy]
        self.radii = [float(r) for r in radii]
        self.stay_radius = min(self.radii, default=0.0)
        self.state = HandState(jitter_m=jitter_m, jerk_mps3=jerk_mps3, track_onset=False)
        self.warm = False

    def __call__(
        self,
        t: float,
        position: np.ndarray | tuple[float, float, float],
        window: SampleWindow | None,
        cap: float,
    ) -> list[float] | None:
        """Take the sample; per area its log-evidence's deficit to the best hypothesis,
        floored at ``-cap``; None while there is no stop point (no evidence). Without a
        ``window`` the estimator starts cold (no evidence until it has settled)."""
        state = self.state
        if not self.warm:
            self.warm = True
            if window is not None:
                times, positions = window.times(), window.positions()
                # only the last WARM_S: the cost stays flat in the window's length
                for i in range(int(np.searchsorted(times, t - WARM_S)), len(times)):
                    ti = float(times[i])
                    if ti < t:
                        state.update(ti, positions[i])
        state.update(t, position)
        if state.spreads[1] > SETTLED_ACCEL_SD:
            return None
        (x, y), (vx, vy), (ax, ay) = state.horizontal
        speed = math.hypot(vx, vy)
        if speed < MIN_SPEED_MPS:
            return None
        ux, uy = vx / speed, vy / speed
        accel = ax * ux + ay * uy
        if -accel < MIN_BRAKE_MPS2:
            return None  # speeding up: too noisy to say where it ends (docs/prediction.md)
        covered = math.hypot(x - self.start[0], y - self.start[1])
        remaining = minimum_jerk_remaining(covered, speed, accel)
        spread = STOP_RELATIVE_ERROR * remaining
        sx, sy = x + remaining * ux, y + remaining * uy
        # the hand stopping where the reach started (a departure called off) is no
        # candidate's, and says nothing about which one: it bounds their deficits
        stay = math.hypot(self.start[0] - sx, self.start[1] - sy) / (self.stay_radius + spread)
        log_p = []
        for (cx, cy), radius in zip(self.centres, self.radii, strict=True):
            miss = math.hypot(cx - sx, cy - sy) / (radius + spread)
            log_p.append(-0.5 * miss * miss)
        top = max(-0.5 * stay * stay, *log_p)
        return [max(v - top, -cap) for v in log_p]
