"""The hand's track is continuous: a run of samples that jumps away from it is held back.

Why: a pose model's gross errors come in runs (measured on real RGB-D wrist tracks: a
mean of about four frames, 4-38 cm off, mostly sideways, docs/sensor-noise.md), and a
run keeps one offset, so it moves with the hand. Within a run the samples look like a
hand; only its two ends are impossible. A run that starts while the hand rests takes it
out of its area, starts a reach there and names whatever target lies that way, often at
a probability of 0.99: the predictor's own outlier filter starts with that reach, too
late to see the jump. A real hand cannot be 5 cm from where its last samples put it one
frame later (that needs some 90 m/s² at 30 Hz), nor arrive anywhere faster than a
reach moves.

So each sample is compared with where the accepted track is heading. A sample further
than ``jump_m``, plus three times the track's mean miss (the sensor's own scatter: some
1 cm a sample for the measured camera, 4 cm for a Kinect's 1.5 cm of white jitter),
plus ``speed_mps`` per second since the track's last sample (the hand's own motion while
the track was not seen), is a jump. Jumped samples that follow one another closely form
a segment that is held back: not an area change, not a reach sample, not in the
tracker's buffer. When a sample comes back to the track the segment was an outlier run
and is dropped. A segment that lasts ``hold_s`` is the hand after all (the track was the
error, or the hand was found again elsewhere): the track moves there and goes on from
its latest sample.

Plain floats: this runs on every sample.
"""

from __future__ import annotations

import math

GUESS_HORIZON_S = 0.15
"""A track's velocity is not extrapolated beyond this (hands decelerate); the fused
method's own outlier filter guesses the same way."""
VELOCITY_SMOOTHING = 0.5
"""Weight of the newest two-sample velocity in the track's velocity (jitter at 30 Hz
alone gives some 0.15 m/s of two-sample velocity)."""

UNSEEN_SPEED_MPS = 1.0
"""How far beyond the track's guess the hand may have got, per second the track was
not seen: its own motion during a dropout (a reach's mean speed is 0.5-1 m/s)."""

SCALE_K = 3.0
"""The bound holds this many times the track's mean miss: a sensor's own scatter (a
camera with 1.5 cm of white jitter misses the guess by about 4 cm a sample, one with
3 mm by about 1 cm) is never a jump."""
SCALE_FORGET = 0.05
"""Weight of the newest miss in the mean miss (it remembers some 20 samples)."""

Point = tuple[float, float, float]


class ContinuityGate:
    """Holds back runs of samples that jump away from the hand's track (module doc)."""

    def __init__(
        self, *, jump_m: float, hold_s: float, speed_mps: float = UNSEEN_SPEED_MPS
    ) -> None:
        self.jump_m = jump_m
        self.speed_mps = speed_mps
        self.hold_s = hold_s
        self._t: float | None = None
        self._x = self._y = self._z = 0.0
        self._vx = self._vy = self._vz = 0.0
        self._scale = jump_m
        """Mean miss of the track's recent samples; starts generous, learns the sensor."""
        self._held: list[tuple[float, Point]] = []
        self.held_back = 0
        """Samples held back and then dropped as outliers, over the run."""

    def accept(self, t: float, point: Point) -> bool:
        """True when the sample at ``t`` continues the hand's track (or re-founds it)."""
        if self._t is None:
            self._restart(t, point)
            return True
        dt = t - self._t
        if dt <= 0.0:
            return not self._held
        x, y, z = point
        ahead = min(dt, GUESS_HORIZON_S)
        guess = (self._x + self._vx * ahead, self._y + self._vy * ahead, self._z + self._vz * ahead)
        miss = math.dist(point, guess)
        scatter = self.jump_m + SCALE_K * self._scale
        on_track = miss <= scatter + self.speed_mps * dt
        held = self._held
        if held:
            t_held, last = held[-1]
            miss_held = math.dist(point, last)
            # a sample as close to the held segment's end as to the track continues it
            if miss_held <= scatter + self.speed_mps * (t - t_held) and not (
                on_track and miss <= miss_held
            ):
                held.append((t, point))
                if t - held[0][0] >= self.hold_s:
                    self._move_to_segment()
                    return True
                return False
        if on_track:
            self.held_back += len(held)
            held.clear()
            if dt <= GUESS_HORIZON_S:  # after a gap the miss is the hand's own motion
                self._scale += SCALE_FORGET * (miss - self._scale)
            self._advance(t, x, y, z, dt)
            return True
        self._held = [(t, point)]
        if self.hold_s <= 0.0:
            self._move_to_segment()
            return True
        return False

    def _advance(self, t: float, x: float, y: float, z: float, dt: float) -> None:
        a = VELOCITY_SMOOTHING
        self._vx += a * ((x - self._x) / dt - self._vx)
        self._vy += a * ((y - self._y) / dt - self._vy)
        self._vz += a * ((z - self._z) / dt - self._vz)
        self._t, self._x, self._y, self._z = t, x, y, z

    def _move_to_segment(self) -> None:
        """The held segment is the hand: the track restarts at its first sample and
        follows it to its latest."""
        held, self._held = self._held, []
        self._restart(*held[0])
        for t, (x, y, z) in held[1:]:
            self._advance(t, x, y, z, t - self._t)  # type: ignore[operator]

    def _restart(self, t: float, point: Point) -> None:
        self._t = t
        self._x, self._y, self._z = point
        self._vx = self._vy = self._vz = 0.0
