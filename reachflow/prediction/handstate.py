"""A hand-state estimator: position, velocity, acceleration and motion onset, per sample.

Why a filter and not a window mean: a least-squares line through the last 0.15 s lags a
hand that accelerates (a reach starts from rest with minimum-jerk acceleration), and a
window mean of positions lags further. A constant-acceleration Kalman filter follows the
hand's own dynamics and gives its velocity at the present sample.

Model: per axis the state (position, velocity, acceleration) under white jerk of
spectral density ``jerk²`` (m²/s⁵), position measured with std ``jitter_m``. The three
axes share the model and are updated together, so they share one symmetric 3×3
covariance (six numbers): the cost per sample is a few dozen float operations, written
out in plain Python (numpy's per-call overhead on 3×3 arrays would cost more than the
whole fused update), independent of how long the hand has been tracked.

Outlier gating: a sample whose normalised innovation (summed over the axes) exceeds
``gate`` (χ² with 3 degrees of freedom: 16.3 is 0.1 %) is ignored; after
``reset_after`` rejections in a row the hand really is elsewhere and the filter restarts
there (the sensor's gross errors come in runs of a few samples; a longer run is a real
jump the filter missed).

Motion onset: the hand starts moving inside its rest area, well before it crosses the
rim, and that is where the lead is. While the hand rests, its rest point follows the
filtered position slowly. Once the hand is ``move_m`` from it and faster than
``moving_mps`` it is moving, and the onset is the last time it was still within
``still_m`` of the rest point: the start of the motion, not the moment it became certain
(a speed threshold alone fires on the filter's velocity noise at rest).
"""

from __future__ import annotations

import math

import numpy as np

CHI2_3_999 = 16.27
"""0.1 % tail of χ² with 3 degrees of freedom."""


class HandState:
    """Constant-acceleration Kalman filter of one hand, with gating and onset detection."""

    def __init__(
        self,
        *,
        jitter_m: float = 0.004,
        jerk_mps3: float = 5.0,
        gate: float = CHI2_3_999,
        reset_after: int = 4,
        rest_mps: float = 0.08,
        moving_mps: float = 0.15,
        still_m: float = 0.006,
        move_m: float = 0.015,
        track_onset: bool = True,
    ) -> None:
        self.r = jitter_m * jitter_m
        self.q = jerk_mps3 * jerk_mps3
        self.gate = gate
        self.reset_after = reset_after
        self.rest_mps = rest_mps
        self.moving_mps = moving_mps
        self.still_m = still_m
        self.move_m = move_m
        self.track_onset = track_onset
        """False: no motion onset (``onset_t`` stays None), a microsecond less a sample
        for an estimator asked only for position, velocity and acceleration."""
        self.t: float | None = None
        self._pos = [0.0, 0.0, 0.0]
        self._vel = [0.0, 0.0, 0.0]
        self._acc = [0.0, 0.0, 0.0]
        self._cov = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        """p00, p01, p02, p11, p12, p22 (position, velocity, acceleration; any axis)."""
        self.rejected = 0
        self.onset_t: float | None = None
        """When the current motion started (None: at rest, or not yet known)."""
        self._rest = [0.0, 0.0, 0.0]
        self._still_t = 0.0
        self._slow = 0

    # ------------------------------------------------------------------ input

    def start(self, t: float, position: np.ndarray) -> None:
        """(Re)start at ``position``: velocity and acceleration unknown."""
        self.t = float(t)
        self._pos = [float(position[0]), float(position[1]), float(position[2])]
        self._vel = [0.0, 0.0, 0.0]
        self._acc = [0.0, 0.0, 0.0]
        self._cov = (self.r, 0.0, 0.0, 1.0, 0.0, 25.0)
        self.rejected = 0
        self.onset_t = None
        self._rest = list(self._pos)
        self._still_t = float(t)
        self._slow = 0

    def update(self, t: float, position: np.ndarray | tuple[float, float, float]) -> bool:
        """Take the sample at ``t`` unless it is gated out; True when taken."""
        if self.t is None:
            self.start(t, position)
            return True
        dt = float(t) - self.t
        if dt <= 0.0:
            return False
        h = 0.5 * dt * dt
        p00, p01, p02, p11, p12, p22 = self._cov
        # P' = F P Fᵀ + Q, written out (F = [[1, dt, h], [0, 1, dt], [0, 0, 1]])
        a0, a1, a2 = p00 + dt * p01 + h * p02, p01 + dt * p11 + h * p12, p02 + dt * p12 + h * p22
        b1, b2 = p11 + dt * p12, p12 + dt * p22
        q, dt2 = self.q, dt * dt
        dt3 = dt2 * dt
        n00 = a0 + dt * a1 + h * a2 + q * dt3 * dt2 / 20.0
        n01 = a1 + dt * a2 + q * dt2 * dt2 / 8.0
        n02 = a2 + q * dt3 / 6.0
        n11 = b1 + dt * b2 + q * dt3 / 3.0
        n12 = b2 + q * dt2 / 2.0
        n22 = p22 + q * dt
        pos, vel, acc = self._pos, self._vel, self._acc
        mx, my, mz = position.tolist() if isinstance(position, np.ndarray) else position
        gx = pos[0] + dt * vel[0] + h * acc[0]
        gy = pos[1] + dt * vel[1] + h * acc[1]
        gz = pos[2] + dt * vel[2] + h * acc[2]
        ex, ey, ez = mx - gx, my - gy, mz - gz
        s = n00 + self.r
        nis = (ex * ex + ey * ey + ez * ez) / s
        if nis > self.gate:
            self.rejected += 1
            if self.rejected >= self.reset_after:
                self.start(t, position)
                return True
            return False
        self.rejected = 0
        k0, k1, k2 = n00 / s, n01 / s, n02 / s
        self._pos = [gx + k0 * ex, gy + k0 * ey, gz + k0 * ez]
        self._vel = [
            vel[0] + dt * acc[0] + k1 * ex,
            vel[1] + dt * acc[1] + k1 * ey,
            vel[2] + dt * acc[2] + k1 * ez,
        ]
        self._acc = [acc[0] + k2 * ex, acc[1] + k2 * ey, acc[2] + k2 * ez]
        self._cov = (
            n00 - k0 * n00,
            n01 - k0 * n01,
            n02 - k0 * n02,
            n11 - k1 * n01,
            n12 - k1 * n02,
            n22 - k2 * n02,
        )
        self.t = float(t)
        if self.track_onset:
            self._track_onset(self.t)
        return True

    def _track_onset(self, t: float) -> None:
        speed = self.speed
        pos, rest = self._pos, self._rest
        ox, oy, oz = pos[0] - rest[0], pos[1] - rest[1], pos[2] - rest[2]
        distance = math.sqrt(ox * ox + oy * oy + oz * oz)
        if self.onset_t is None:
            if distance <= self.still_m:
                self._still_t = t
                # the rest point drifts with the resting hand
                self._rest = [rest[0] + 0.1 * ox, rest[1] + 0.1 * oy, rest[2] + 0.1 * oz]
            elif distance >= self.move_m and speed >= self.moving_mps:
                self.onset_t = self._still_t
            return
        self._slow = self._slow + 1 if speed < self.rest_mps else 0
        if self._slow >= 3:  # at rest again: a new rest point
            self.onset_t = None
            self._rest = list(pos)
            self._still_t = t
            self._slow = 0

    # ------------------------------------------------------------------ output

    @property
    def position(self) -> np.ndarray:
        return np.array(self._pos)

    @property
    def velocity(self) -> np.ndarray:
        return np.array(self._vel)

    @property
    def velocity_tuple(self) -> tuple[float, float, float]:
        """The velocity without building an array (the per-sample path)."""
        v = self._vel
        return (v[0], v[1], v[2])

    @property
    def horizontal(
        self,
    ) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """Horizontal position, velocity and acceleration, as plain floats (the
        per-sample path of the kinematic evidence)."""
        p, v, a = self._pos, self._vel, self._acc
        return (p[0], p[1]), (v[0], v[1]), (a[0], a[1])

    @property
    def spreads(self) -> tuple[float, float]:
        """Standard deviations of the velocity and the acceleration estimates, per
        axis: large while the filter has not settled (its first samples)."""
        c = self._cov
        return math.sqrt(max(c[3], 0.0)), math.sqrt(max(c[5], 0.0))

    @property
    def acceleration(self) -> np.ndarray:
        return np.array(self._acc)

    @property
    def speed(self) -> float:
        v = self._vel
        return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])

    def time_to_reach(self, centre: np.ndarray, radius: float) -> float | None:
        """Seconds until the hand crosses the rim of a vertical cylinder of ``radius``
        around ``centre`` (horizontal), at its current closing speed; 0 inside; None
        when it is not closing in."""
        dx = float(centre[0]) - self._pos[0]
        dy = float(centre[1]) - self._pos[1]
        distance = math.hypot(dx, dy)
        if distance <= radius:
            return 0.0
        closing = (self._vel[0] * dx + self._vel[1] * dy) / distance
        if closing <= 1e-3:
            return None
        return (distance - radius) / closing
