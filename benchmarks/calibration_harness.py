"""How calibrated are the fused method's per-area probabilities, sample by sample?

``reachflow eval`` scores the decisions it sees, which are emitted only when they change,
so its Brier score is taken where the margin was just crossed. A dispatcher that pauses
on P(its area) >= a threshold reads the probabilities at every moment, so this harness
records them on every sample of every judged reach (between the last sample in the
origin and the first in the target) and scores them against the area the hand entered,
for several ``temperature`` values at once (p^(1/T), renormalised, is what the predictor
emits with that temperature; decisions do not depend on it):

    python benchmarks/calibration_harness.py --seeds 3 --temperature 1 2 3 4
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
from prediction_harness import EVAL_FOLDER, REAL_FOLDER, variant

from reachflow.compare import evaluate_workcell
from reachflow.evaluation import calibration_figures
from reachflow.host import load_host
from reachflow.prediction.fused import FusedPredictor
from reachflow.workcell import load_workcell


def recorded_scores(workcell: Any, host: Any) -> tuple[list[tuple[float, dict]], list[dict]]:
    """(t, probabilities) of every fused update of one replay, and the judge's records."""
    samples: list[tuple[float, dict]] = []
    original = FusedPredictor.update

    def update(self: FusedPredictor, t: float, position: np.ndarray, window: Any) -> Any:
        decision = original(self, t, position, window)
        samples.append((float(t), dict(decision.probabilities or decision.scores)))
        return decision

    FusedPredictor.update = update  # type: ignore[method-assign]
    try:
        report = evaluate_workcell(workcell, host, methods=["fused"])
    finally:
        FusedPredictor.update = original  # type: ignore[method-assign]
    return samples, report["methods"]["fused"]["records"]


def pairs_for(
    samples: list[tuple[float, dict]], records: list[dict], temperature: float
) -> list[tuple[float, int]]:
    """(probability, outcome) of every scored area on every sample of a judged reach."""
    out: list[tuple[float, int]] = []
    times = np.array([t for t, _ in samples])
    for r in records:
        if r["verdict"] == "demonstration":
            continue
        lo, hi = np.searchsorted(times, [r["t_leave"], r["t_enter"]])
        for _, scores in samples[lo:hi]:
            if len(scores) < 2:
                continue
            p = np.array(list(scores.values())) ** (1.0 / temperature)
            p /= p.sum()
            out += [(float(q), int(a == r["target"])) for a, q in zip(scores, p, strict=True)]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--seeds", type=int, default=1, help="sessions per synthetic layout")
    parser.add_argument("--temperature", type=float, nargs="+", default=[1.0, 2.0, 3.0])
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--layout", action="append", help="substring of a set's file name")
    args = parser.parse_args(argv)
    from prediction_harness import parse_sets

    options = parse_sets(args.set)
    host = load_host()
    files: list[Path] = sorted(EVAL_FOLDER.glob("*.yaml")) + sorted(REAL_FOLDER.glob("*.yaml"))
    if args.layout:
        files = [f for f in files if any(part in f.name for part in args.layout)]
    header = "".join(f"{'T=' + format(t, 'g'):>16}" for t in args.temperature)
    print(f"{'set':<24}{'pairs':>8}{header}   (Brier; ECE)")
    for path in files:
        workcell = load_workcell(path, host)
        seeds: list[int | None] = [None]
        if workcell.sensor.type != "replay":
            seeds += [9000 + i for i in range(args.seeds - 1)]
        runs = [recorded_scores(variant(workcell, s, options), host) for s in seeds]
        cells = []
        for temperature in args.temperature:
            pairs = [p for samples, records in runs for p in pairs_for(samples, records,
                                                                       temperature)]
            figures = calibration_figures(pairs)
            n = max(1, figures["pairs"])
            ece = sum(abs(b["p"] - b["observed"]) * b["count"] for b in figures["reliability"])
            cells.append(f"{figures['brier'] or 0:>9.3f}; {ece / n:.3f}")
        print(f"{path.stem:<24}{len(pairs):>8}{''.join(f'{c:>16}' for c in cells)}",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
