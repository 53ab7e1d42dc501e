"""The sensor watching the simulated operator: a Kinect with a pose network behind it.

What it models, each from the thesis' observations (THESIS-NOTES.md, "Sensing"):

- an effective sample rate that wanders between bounds (frames dropped while the
  network is busy, or by the RGB/depth pairing), so intervals are irregular;
- wrist jitter, independent per axis;
- dropout bursts: whole runs of samples with no hand (reflections, shadows, occlusion);
- depth outliers: the keypoint pixel lands on the background, so the point jumps away
  from the sensor along its ray.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from reachflow.geometry import Area
from reachflow.simulate.params import OperatorParams
from reachflow.simulate.paths import inside

OUTLIER_REDRAWS = 5
"""Tries to place an outlier outside every area before the sample is left unharmed."""


def sample_times(duration: float, rng: np.random.Generator, params: OperatorParams) -> np.ndarray:
    """Sample times from 0 to ``duration``; every interval within the rate bounds."""
    low, high = params.rate_range
    shortest, longest = 1.0 / high, 1.0 / low
    times = [0.0]
    t = 0.0
    while t < duration:
        rate = rng.uniform(low, high)
        until = t + rng.uniform(*params.rate_change_s)
        count = max(1, int((until - t) * rate) + 1)
        steps = np.clip(rng.uniform(0.75, 1.25, count) / rate, shortest, longest)
        for step in steps:
            t += float(step)
            if t > duration:
                break
            times.append(t)
    return np.array(times)


def dropout_mask(times: np.ndarray, rng: np.random.Generator, params: OperatorParams) -> np.ndarray:
    """True where the hand is lost: bursts alternating with exponentially long good spells.

    A burst lasts ``dropout_burst_s`` (uniform); good spells average
    ``burst·(1 − f)/f`` so that bursts cover a fraction ``f`` of the time.
    """
    lost = np.zeros(len(times), dtype=bool)
    f = params.dropout.fraction
    if f <= 0 or len(times) == 0:
        return lost
    burst_mean = float(np.mean(params.dropout.burst_s))
    good_mean = burst_mean * (1.0 - f) / f
    t, end = 0.0, float(times[-1])
    while t <= end:
        t += rng.exponential(good_mean)
        burst = rng.uniform(*params.dropout.burst_s)
        lost |= (times >= t) & (times < t + burst)
        t += burst
    return lost


def add_jitter(clean: np.ndarray, rng: np.random.Generator, params: OperatorParams) -> np.ndarray:
    return clean + rng.normal(0.0, params.jitter_m, size=clean.shape)


def add_outliers(
    positions: np.ndarray,
    lost: np.ndarray,
    areas: Iterable[Area],
    rng: np.random.Generator,
    params: OperatorParams,
) -> tuple[np.ndarray, np.ndarray]:
    """Move some valid samples away from the sensor along its ray; returns (positions, mask).

    Unless ``outliers_into_areas``, an outlier that would land inside a key-area is drawn
    again, and left out after :data:`OUTLIER_REDRAWS` tries, so the areas the track
    visits stay the intended ones.
    """
    positions = positions.copy()
    chosen = (~lost) & (rng.uniform(size=len(positions)) < params.outliers.fraction)
    sensor = np.asarray(params.sensor_xyz, dtype=float)
    areas = list(areas)
    mask = np.zeros(len(positions), dtype=bool)
    for i in np.flatnonzero(chosen):
        ray = positions[i] - sensor
        norm = float(np.linalg.norm(ray))
        if norm < 1e-9:
            continue
        for _ in range(OUTLIER_REDRAWS):
            jumped = positions[i] + ray / norm * rng.uniform(*params.outliers.jump_m)
            if params.outliers.into_areas or not any(
                inside(a, jumped[None, :])[0] for a in areas
            ):
                positions[i] = jumped
                mask[i] = True
                break
    return positions, mask
