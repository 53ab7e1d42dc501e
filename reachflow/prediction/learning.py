"""Turning demonstrations into class models: RTG, then a Gaussian mixture fit.

Seeds are derived from the predictor's seed and the class name, so learning the same
motion from the same samples gives the same model whatever else the library holds.
"""

from __future__ import annotations

import zlib

import numpy as np

from reachflow.prediction.gmm import Mixture, fit_mixture, spread_along
from reachflow.prediction.rtg import generate_for_each, generate_trajectories


def class_rng(seed: int, origin: str, target: str, fit_number: int) -> np.random.Generator:
    """A reproducible generator for one fit of one class."""
    salt = zlib.crc32(f"{origin}\x00{target}".encode())
    return np.random.default_rng([seed, salt, fit_number])


def time_indexed(trajectories: np.ndarray) -> np.ndarray:
    """Append the sample-count time index 0, 1, … to every point of (B, L, D) -> (B, L, D+1)."""
    b, length, _ = trajectories.shape
    index = np.broadcast_to(np.arange(length, dtype=float)[None, :, None], (b, length, 1))
    return np.concatenate((trajectories, index), axis=2)


def rtg_points(
    demonstrations: list[np.ndarray],
    trajectories: int,
    delta: float,
    rng: np.random.Generator,
    *,
    include_demonstrations: bool,
) -> list[np.ndarray]:
    """RTG variants of each demonstration, ``trajectories`` in all, split evenly."""
    per_demo = max(1, trajectories // max(1, len(demonstrations)))
    if len({d.shape for d in demonstrations}) == 1:  # resampled reaches: one batch
        batches = list(generate_for_each(np.stack(demonstrations), per_demo, delta, rng))
    else:
        batches = [generate_trajectories(d, per_demo, delta, rng) for d in demonstrations]
    out = []
    for demo, generated in zip(demonstrations, batches, strict=True):
        if include_demonstrations:
            generated = np.concatenate((demo[None], generated), axis=0)
        out.append(generated)
    return out


def fit_class_mixture(
    sets: list[np.ndarray],
    components: int,
    *,
    seed: int,
    reg_covar: float,
    init_along: np.ndarray | None,
) -> Mixture:
    """Fit one mixture to every point of every (B, L, D) set in ``sets``."""
    points = np.concatenate([s.reshape(-1, s.shape[-1]) for s in sets], axis=0)
    means_init = None if init_along is None else spread_along(init_along, components)
    return fit_mixture(
        points, components, seed=seed, means_init=means_init, reg_covar=reg_covar
    )
