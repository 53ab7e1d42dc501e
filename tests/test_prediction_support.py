"""Shared helpers for the prediction tests: a small layout and clean synthetic reaches.

(Named test_prediction_* so it stays with the prediction tests; it holds no tests.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachflow.geometry import Area
from reachflow.host import PluginHost, load_host

Z = 0.80


def builtins() -> PluginHost:
    """A host with the built-in plugin only: the ``fused`` and ``thesis`` predictor types."""
    return load_host(autoload=False)


def layout() -> dict[str, Area]:
    """N in front; A to the right, B to the left (both critical); C far ahead."""
    return {
        "N": Area("N", (0.30, 0.00, Z), 0.06, 0.10),
        "A": Area("A", (0.75, -0.35, Z), 0.06, 0.10, critical=True),
        "B": Area("B", (0.75, 0.35, Z), 0.06, 0.10, critical=True),
        "C": Area("C", (1.10, 0.00, Z), 0.06, 0.10),
    }


def reach(
    areas: dict[str, Area],
    origin: str,
    target: str,
    *,
    rate_hz: float = 30.0,
    duration_s: float = 1.0,
    lift_m: float = 0.08,
    noise_m: float = 0.0,
    seed: int = 0,
    t0: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """A minimum-jerk reach from the edge of ``origin`` to the edge of ``target``.

    Starts at the point of the origin's rim facing the target, ends on the target's rim
    facing the origin, with a sine-shaped lift; optional Gaussian jitter.
    """
    a = np.array(areas[origin].center)
    b = np.array(areas[target].center)
    direction = (b - a) / np.linalg.norm((b - a)[:2])
    start = a + direction * areas[origin].radius
    end = b - direction * areas[target].radius
    times = t0 + np.arange(0.0, duration_s + 1e-9, 1.0 / rate_hz)
    tau = (times - t0) / duration_s
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    path = start + s[:, None] * (end - start)
    path[:, 2] += lift_m * np.sin(np.pi * s)
    if noise_m:
        path += np.random.default_rng(seed).normal(0.0, noise_m, path.shape)
    return times, path


@dataclass
class Window:
    """A SampleWindow over fixed arrays (the tracker's TTL buffer stand-in)."""

    t: np.ndarray
    p: np.ndarray

    def times(self) -> np.ndarray:
        return self.t

    def positions(self) -> np.ndarray:
        return self.p


def feed(predictor, origin: str, times: np.ndarray, positions: np.ndarray, upto: int | None = None):  # type: ignore[no-untyped-def]
    """Run one reach through a predictor; the decisions after each sample."""
    upto = len(times) if upto is None else upto
    predictor.begin_reach(origin, float(times[0]), positions[0])
    decisions = []
    for i in range(1, upto):
        window = Window(times[: i + 1], positions[: i + 1])
        decisions.append(predictor.update(float(times[i]), positions[i], window))
    predictor.end_reach()
    return decisions
