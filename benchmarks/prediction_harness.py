"""Tune the prediction methods on the evaluation layouts, sessions simulated once.

``reachflow eval`` judges one workcell with its own seed; this harness runs the same
evaluation on several seeds of every ``workcells/eval/*.yaml``, with
``prediction.options`` overridden from the command line, so a tuning knob can be
compared across layouts in one run:

    python benchmarks/prediction_harness.py --seeds 3 --set margin=0.8 --method fused

``--real`` adds the real-operator sets (``workcells/eval/real/*.yaml``, one session each:
a replay has no seed); ``--track KEY=VALUE`` overrides a ``tracking:`` option, which the
real sets' distance gate (``min_distance_m``) needs. Columns include false and stray
stops, the only bad calls possible on a set with one critical area.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from reachflow.compare import evaluate_workcell
from reachflow.host import PluginHost, load_host
from reachflow.workcell import load_workcell
from reachflow.workcell.model import Workcell

EVAL_FOLDER = Path(__file__).resolve().parent.parent / "workcells" / "eval"


REAL_FOLDER = EVAL_FOLDER / "real"


def variant(
    workcell: Workcell,
    seed: int | None,
    options: Mapping[str, Any],
    tracking: Mapping[str, Any] | None = None,
    reactions: Mapping[str, Any] | None = None,
) -> Workcell:
    """The same layout with another operator session (seed), prediction, tracking and
    reactions options."""
    sensor = workcell.sensor
    if seed is not None:
        sensor = replace(sensor, options={**sensor.options, "seed": seed})
    prediction = replace(workcell.prediction, options={**workcell.prediction.options, **options})
    track = replace(workcell.tracking, **tracking) if tracking else workcell.tracking
    react = replace(workcell.reactions, **reactions) if reactions else workcell.reactions
    return replace(
        workcell, sensor=sensor, prediction=prediction, tracking=track, reactions=react
    )


def evaluate(
    host: PluginHost,
    workcell: Workcell,
    seeds: list[int | None],
    method: str,
    options: Mapping[str, Any],
    tracking: Mapping[str, Any] | None = None,
    reactions: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """``reachflow eval`` figures summed over sessions; the median lead over all of them."""
    total = {"critical_reaches": 0, "in_time": 0, "wrong": 0, "false_stops": 0, "stray_stops": 0}
    leads: list[float] = []
    for seed in seeds:
        cell = variant(workcell, seed, options, tracking, reactions)
        report = evaluate_workcell(cell, host, methods=[method])
        figures = report["methods"][method]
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
    parser.add_argument("--track", action="append", default=[], metavar="KEY=VALUE",
                        help="override a tracking option (every method)")
    parser.add_argument("--react", action="append", default=[], metavar="KEY=VALUE",
                        help="override a reactions option (pause_probability: the judge "
                        "counts every area held at it)")
    parser.add_argument("--real", action="store_true", help="add the real-operator sets")
    args = parser.parse_args(argv)
    options = parse_sets(args.set)
    tracking = parse_sets(args.track)
    reactions = parse_sets(args.react)
    host = load_host()
    files = sorted(EVAL_FOLDER.glob("*.yaml"))
    if args.real:
        files += sorted(REAL_FOLDER.glob("*.yaml"))
    if args.layout:
        files = [f for f in files if any(part in f.name for part in args.layout)]
    print(f"{'layout':<22}{'method':<15}{'critical':>9}{'in time':>9}{'wrong':>8}"
          f"{'f.stops':>8}{'stray':>6}{'lead s':>8}")
    for path in files:
        workcell = load_workcell(path, host)
        seeds: list[int | None] = [None]  # None: the file's seed; a replay has no other
        if workcell.sensor.type != "replay":
            seeds += [9000 + i for i in range(args.seeds - 1)]
        for method in args.method or ["fused", "thesis"]:
            f = evaluate(
                host, workcell, seeds, method, options if method == "fused" else {}, tracking,
                reactions,
            )
            print(
                f"{path.stem:<22}{method:<15}{f['critical_reaches']:>9}{f['in_time_rate']:>9.1%}"
                f"{f['wrong_rate']:>8.1%}{f['false_stops']:>8}{f['stray_stops']:>6}"
                f"{f['median_lead_s']:>8.2f}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
