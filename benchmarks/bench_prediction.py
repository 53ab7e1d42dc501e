"""Prediction benchmarks: per-sample update cost and the cost of learning one motion.

    python benchmarks/bench_prediction.py

Prints a table; asserts nothing. Goals (the brief): fused update <= 50 µs per sample
and flat in the window length, hand-state estimator included (it runs inside every fused
update, with either ``heading_velocity``); learning one motion (RTG + mixture fit)
<= 20 ms. A plain reference is timed in the same run, so a slow shared machine shows as
a slow reference too: one softmax over 25 scores in numpy, and the estimator alone.
"""

from __future__ import annotations

import statistics
import time
from itertools import permutations

import numpy as np

from reachflow.geometry import Area
from reachflow.host import load_host
from reachflow.prediction import make_predictor
from reachflow.workcell.model import PredictionConfig

WINDOWS = (10, 50, 200)
CLASSES = 25


def bench_areas() -> dict[str, Area]:
    """Six areas on a circle: 30 possible motion classes."""
    out = {}
    for i in range(6):
        a = 2 * np.pi * i / 6
        c = (0.7 + 0.35 * np.cos(a), 0.35 * np.sin(a), 0.8)
        out[f"A{i}"] = Area(f"A{i}", c, 0.06, 0.10, critical=i % 2 == 0)
    return out


def synthetic_reach(areas, origin, target, rng, rate=30.0):  # type: ignore[no-untyped-def]
    a, b = np.array(areas[origin].center), np.array(areas[target].center)
    duration = 0.6 + np.linalg.norm(b - a)
    t = np.arange(0, duration, 1 / rate)
    s = 10 * (t / duration) ** 3 - 15 * (t / duration) ** 4 + 6 * (t / duration) ** 5
    p = a + s[:, None] * (b - a)
    p[:, 2] += 0.1 * np.sin(np.pi * s)
    return t, p + rng.normal(0, 0.015, p.shape)


class FixedWindow:
    def __init__(self, times: np.ndarray, positions: np.ndarray) -> None:
        self._t, self._p = times, positions

    def times(self) -> np.ndarray:
        return self._t

    def positions(self) -> np.ndarray:
        return self._p


def trained(method: str, areas, rng):  # type: ignore[no-untyped-def]
    p = make_predictor(load_host(autoload=False), PredictionConfig(method=method), areas)
    learn_ms = []
    for origin, target in list(permutations(areas, 2))[:CLASSES]:
        t, x = synthetic_reach(areas, origin, target, rng)
        start = time.perf_counter()
        p.learn(origin, target, t, x)
        learn_ms.append((time.perf_counter() - start) * 1e3)
    return p, learn_ms


def update_us(p, window: int, origin: str | None, rng, repeats: int = 300) -> float:  # type: ignore[no-untyped-def]
    """Median µs per update with a TTL window of ``window`` samples (best of 3 rounds:
    the machine is shared, the best round is the method's own cost)."""
    return min(_update_round(p, window, origin, rng, repeats) for _ in range(3))


def _update_round(p, window: int, origin: str | None, rng, repeats: int) -> float:  # type: ignore[no-untyped-def]
    t = np.arange(window + repeats) / 30.0
    # the hand circles at 0.8 m/s: fast enough that every sample carries heading evidence
    x = np.stack(
        [0.7 + 0.2 * np.cos(4 * t), 0.2 * np.sin(4 * t), 0.85 + 0.0 * t], axis=1
    ) + rng.normal(0, 0.01, (t.size, 3))
    p.begin_reach(origin, float(t[0]), x[0])
    samples = []
    for i in range(window, window + repeats):
        w = FixedWindow(t[i - window + 1 : i + 1], x[i - window + 1 : i + 1])
        start = time.perf_counter()
        p.update(float(t[i]), x[i], w)
        samples.append((time.perf_counter() - start) * 1e6)
    p.end_reach()
    return statistics.median(samples)


def reference_us(rng, repeats: int = 2000) -> dict[str, float]:  # type: ignore[no-untyped-def]
    """Plain references on this machine, now: a numpy softmax over CLASSES scores, and
    one hand-state estimator update (median µs, best of 3 rounds)."""
    from reachflow.prediction.base import probabilities
    from reachflow.prediction.handstate import HandState

    scores = rng.normal(size=CLASSES)
    x = rng.normal(0.0, 0.003, (repeats, 3))

    def softmax_round() -> float:
        samples = []
        for _ in range(repeats):
            start = time.perf_counter()
            probabilities(scores)
            samples.append((time.perf_counter() - start) * 1e6)
        return statistics.median(samples)

    def state_round(offset: float) -> float:
        f = HandState()
        samples = []
        for i in range(repeats):
            start = time.perf_counter()
            f.update(offset + i / 30.0, x[i])
            samples.append((time.perf_counter() - start) * 1e6)
        return statistics.median(samples)

    return {
        "numpy softmax, 25 scores": min(softmax_round() for _ in range(3)),
        "hand-state estimator alone": min(state_round(100.0 * r) for r in range(3)),
    }


def main() -> None:
    import sklearn.mixture  # noqa: F401  (a one-time import, not the cost of learning)

    areas = bench_areas()
    rng = np.random.default_rng(0)
    results = {}
    for method in ("fused", "thesis"):
        p, learn_ms = trained(method, areas, rng)
        row = {w: update_us(p, w, "A0", rng) for w in WINDOWS}
        results[method] = (row, learn_ms, p)
    fused = results["fused"][2]
    all_classes = {w: update_us(fused, w, None, rng) for w in WINDOWS}
    window, _ = trained("fused", areas, np.random.default_rng(0))
    window.settings = type(window.settings).from_options({"heading_velocity": "window"})
    window_row = {w: update_us(window, w, "A0", rng) for w in WINDOWS}
    no_prior, _ = trained("fused", areas, np.random.default_rng(0))
    no_prior.settings = type(no_prior.settings).from_options({"prior_weight": 0.0})
    no_prior_row = {w: update_us(no_prior, w, "A0", rng) for w in WINDOWS}
    references = reference_us(rng)

    print(f"per-sample update, {CLASSES} motion classes (median µs)")
    print(f"{'method':<28}" + "".join(f"{'window ' + str(w):>12}" for w in WINDOWS))
    for method, (row, _, _) in results.items():
        label = f"{method} (origin A0)" if method == "fused" else f"{method} (all classes)"
        print(f"{label:<28}" + "".join(f"{row[w]:>12.1f}" for w in WINDOWS))
    label = "fused (origin unknown: all)"
    print(f"{label:<28}" + "".join(f"{all_classes[w]:>12.1f}" for w in WINDOWS))
    label = "fused, window velocity"
    print(f"{label:<28}" + "".join(f"{window_row[w]:>12.1f}" for w in WINDOWS))
    label = "fused, transition prior off"
    print(f"{label:<28}" + "".join(f"{no_prior_row[w]:>12.1f}" for w in WINDOWS))
    for label, us in references.items():
        print(f"{'  ref: ' + label:<28}{us:>12.1f}")
    print()
    print("learning one motion (RTG + mixture fit), ms")
    print(f"{'method':<28}{'median':>12}{'max':>12}")
    for method, (_, learn_ms, _) in results.items():
        print(f"{method:<28}{statistics.median(learn_ms):>12.1f}{max(learn_ms):>12.1f}")
    # adapting a known class (fused): refit from the kept history of reaches
    t, x = synthetic_reach(areas, "A0", "A1", rng)
    adapt_ms = []
    for _ in range(6):
        start = time.perf_counter()
        fused.learn("A0", "A1", t, x)
        adapt_ms.append((time.perf_counter() - start) * 1e3)
    print(f"{'fused adapt (5 kept reaches)':<28}{statistics.median(adapt_ms):>12.1f}"
          f"{max(adapt_ms):>12.1f}")


if __name__ == "__main__":
    main()
