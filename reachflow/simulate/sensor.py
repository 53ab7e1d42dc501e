"""The sensor watching the simulated operator: an RGB-D camera with a pose network behind it.

What it models, fitted to a real camera and pose model (docs/sensor-noise.md) by default,
or the thesis' Kinect (THESIS-NOTES.md, "Sensing"; ``params.KINECT_NOISE``):

- a sample rate, regular or wandering between bounds (frames dropped while the network
  is busy, or by the RGB/depth pairing), so intervals may be irregular;
- wrist jitter, independent per axis, AR(1)-correlated from sample to sample (samples
  a frame apart err alike: averaging two removes less noise than white noise suggests);
- dropout bursts: whole runs of samples with no hand (reflections, shadows, occlusion);
- gross errors in runs: the keypoint lands elsewhere in the image (sideways) or on the
  background depth (away from the sensor along its ray), and stays there a few frames.
"""

from __future__ import annotations

import math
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
    """``clean`` (N, 3) plus stationary AR(1) noise along the rows, std ``jitter_m``.

    e₀ ~ N(0, σ), eᵢ = φ·eᵢ₋₁ + √(1 − φ²)·σ·nᵢ: the same draws as white noise (φ = 0
    gives exactly the white jitter), so a single row (a closed-loop sensor sampling one
    position at a time) has the marginal std.
    """
    noise = rng.normal(0.0, params.jitter_m, size=clean.shape)
    phi = params.jitter_ar1
    if phi > 0.0 and len(noise) > 1:
        scale = math.sqrt(1.0 - phi * phi)
        noise[1:] *= scale
        noise = lfilter_ar1(noise, phi)
    return clean + noise


def lfilter_ar1(innovations: np.ndarray, phi: float) -> np.ndarray:
    """eᵢ = φ·eᵢ₋₁ + innovationsᵢ along axis 0 (e₀ = innovations₀)."""
    out = np.array(innovations, dtype=float)
    for i in range(1, len(out)):
        out[i] += phi * out[i - 1]
    return out


def add_outliers(
    positions: np.ndarray,
    lost: np.ndarray,
    areas: Iterable[Area],
    rng: np.random.Generator,
    params: OperatorParams,
) -> tuple[np.ndarray, np.ndarray]:
    """Move runs of valid samples off the hand; returns (positions, mask).

    A run starts at a sample with probability ``fraction / run_frames`` and lasts a
    geometric number of samples of mean ``run_frames``, so about ``fraction`` of the
    samples are outliers. The whole run keeps one offset of ``jump_m``: with probability
    ``lateral`` across the sensor ray (the keypoint elsewhere in the image), otherwise
    along it away from the sensor (background depth). Unless ``into_areas``, a run that
    would put a sample inside a key-area is drawn again, and left out after
    :data:`OUTLIER_REDRAWS` tries, so the areas the track visits stay the intended ones.
    """
    o = params.outliers
    positions = positions.copy()
    n = len(positions)
    mask = np.zeros(n, dtype=bool)
    if o.fraction <= 0.0 or n == 0:
        return positions, mask
    single = o.run_frames <= 1.0 and o.lateral <= 0.0
    start_p = o.fraction if single else min(1.0, o.fraction / o.run_frames)
    starts = (~lost) & (rng.uniform(size=n) < start_p)
    sensor = np.asarray(params.sensor_xyz, dtype=float)
    areas = list(areas)
    i_next = 0
    for i in np.flatnonzero(starts):
        if i < i_next:
            continue
        length = 1 if o.run_frames <= 1.0 else int(rng.geometric(1.0 / o.run_frames))
        run = np.arange(i, min(n, i + length))
        run = run[~lost[run]]
        i_next = i + length
        ray = positions[i] - sensor
        norm = float(np.linalg.norm(ray))
        if norm < 1e-9:
            continue
        ray /= norm
        for _ in range(OUTLIER_REDRAWS):
            offset = _outlier_offset(ray, rng, params, single)
            jumped = positions[run] + offset
            if o.into_areas or not any(inside(a, jumped).any() for a in areas):
                positions[run] = jumped
                mask[run] = True
                break
    return positions, mask


def _outlier_offset(
    ray: np.ndarray, rng: np.random.Generator, params: OperatorParams, single: bool
) -> np.ndarray:
    """One run's offset: ``jump_m`` along ``ray`` (unit, from the sensor), or across it."""
    size = rng.uniform(*params.outliers.jump_m)
    if single or rng.uniform() >= params.outliers.lateral:
        return ray * size
    across = np.cross(ray, rng.normal(size=3))
    norm = float(np.linalg.norm(across))
    return ray * size if norm < 1e-9 else across / norm * size
