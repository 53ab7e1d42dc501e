"""Tune the prediction methods on the evaluation layouts, sessions simulated once.

``reachflow eval`` judges one workcell with its own seed; this harness replays several
seeds of every ``workcells/eval/*.yaml`` through the real tracker and judge, with
``prediction.options`` overridden from the command line, so a tuning knob can be
compared across layouts in one run:

    python benchmarks/prediction_harness.py --seeds 3 --set margin=0.8 --method fused
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from reachflow.clock import SimulatedClock
from reachflow.evaluation import judge_events
from reachflow.geometry import Area
from reachflow.host import load_host
from reachflow.prediction import make_predictor
from reachflow.samples import HandSample
from reachflow.simulate import simulate_for_workcell
from reachflow.tracker import Tracker
from reachflow.workcell import load_workcell
from reachflow.workcell.model import ComponentConfig, PredictionConfig, TrackingConfig, Workcell

EVAL_FOLDER = Path(__file__).resolve().parent.parent / "workcells" / "eval"


def replay(
    areas: Mapping[str, Area],
    times: np.ndarray,
    positions: np.ndarray,
    method: str,
    options: Mapping[str, Any] | None = None,
    tracking: TrackingConfig | None = None,
) -> list[dict[str, Any]]:
    """Area, motion and prediction events of one session, from an empty library."""
    workcell = Workcell(
        path=None,
        name="harness",
        sensor=ComponentConfig("replay", {}, "sensor"),
        areas=dict(areas),
        tracking=tracking or TrackingConfig(),
        prediction=PredictionConfig(method=method, options=dict(options or {})),
    )
    predictor = make_predictor(workcell.prediction, workcell.areas)
    clock = SimulatedClock()
    events: list[dict[str, Any]] = []

    def emit(type: str, **fields: Any) -> dict[str, Any]:
        event = {"t": clock.now(), "type": type, **fields}
        if type != "hand":
            events.append(event)
        return event

    tracker = Tracker(workcell, predictor, clock, emit)
    for t, p in zip(times.tolist(), positions.tolist(), strict=True):
        clock.advance_to(t)
        tracker.observe(HandSample(t, None if p[0] != p[0] else (p[0], p[1], p[2])))
    return events


def evaluate(
    workcell: Workcell, sessions: list[Any], method: str, options: Mapping[str, Any]
) -> dict[str, Any]:
    """Figures summed over sessions; the median lead over all in-time reaches."""
    total = {"critical_reaches": 0, "in_time": 0, "wrong": 0, "false_stops": 0}
    leads: list[float] = []
    for s in sessions:
        events = replay(workcell.areas, s.times, s.positions, method, options, workcell.tracking)
        figures = judge_events(workcell.areas, events)
        for key in total:
            total[key] += figures[key]
        leads += [
            r["lead"] for r in figures["records"] if r["verdict"] == "in_time" and r["lead"]
        ]
    n = max(1, total["critical_reaches"])
    return {
        **total,
        "in_time_rate": total["in_time"] / n,
        "wrong_rate": total["wrong"] / n,
        "median_lead_s": statistics.median(leads) if leads else float("nan"),
    }


def parse_sets(items: list[str]) -> dict[str, Any]:
    options: dict[str, Any] = {}
    for item in items:
        key, _, value = item.partition("=")
        lowered = value.lower()
        if lowered in ("true", "false"):
            options[key] = lowered == "true"
        else:
            options[key] = float(value) if any(c in value for c in ".e") else int(value)
    return options


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--seeds", type=int, default=1, help="sessions per layout")
    parser.add_argument("--method", action="append", help="fused and/or thesis")
    parser.add_argument("--layout", action="append", help="substring of an eval file name")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a prediction option (fused only)")
    args = parser.parse_args(argv)
    options = parse_sets(args.set)
    host = load_host()
    files = sorted(EVAL_FOLDER.glob("*.yaml"))
    if args.layout:
        files = [f for f in files if any(part in f.name for part in args.layout)]
    print(f"{'layout':<18}{'method':<8}{'critical':>9}{'in time':>9}{'wrong':>8}"
          f"{'f.stops':>8}{'lead s':>8}")
    for path in files:
        workcell = load_workcell(path, host)
        seeds = [None] + [9000 + i for i in range(args.seeds - 1)]  # None: the file's seed
        sessions = [simulate_for_workcell(workcell, seed=seed) for seed in seeds]
        for method in args.method or ["fused", "thesis"]:
            f = evaluate(workcell, sessions, method, options if method == "fused" else {})
            print(
                f"{path.stem:<18}{method:<8}{f['critical_reaches']:>9}{f['in_time_rate']:>9.1%}"
                f"{f['wrong_rate']:>8.1%}{f['false_stops']:>8}{f['median_lead_s']:>8.2f}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
