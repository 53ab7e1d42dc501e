"""``reachflow eval``: replay one workcell's data once per prediction method and judge each.

Every method starts from an empty motion library and learns online from the track, so
the first reach of each motion class is its demonstration (not judged) for all of them
alike. The library file is neither read nor written, and the robot and the workcell's
outputs stay out of it: this judges predictions, nothing else.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from reachflow.host import PluginHost
from reachflow.workcell.model import Workcell

if TYPE_CHECKING:
    from reachflow.progress import RunProgress

REFERENCE_METHODS = ("thesis", "thesis-aligned")
"""The thesis as written (its TTL window) and departure-aligned: claims of a gain over
the thesis are made against the stronger of the two (docs/prediction.md)."""

TABLE_COLUMNS = [
    ("critical_reaches", "critical", "{}"),
    ("in_time_rate", "in time", "{:.1%}"),
    ("wrong_rate", "wrong", "{:.1%}"),
    ("false_stops", "false stops", "{}"),
    ("stray_stops", "stray stops", "{}"),
    ("median_lead_s", "median lead", "{:.2f} s"),
]


def methods_to_compare(workcell: Workcell, methods: Sequence[str] | None) -> list[str]:
    """The workcell's own method first, then both thesis references, without repeats."""
    chosen = list(methods) if methods else [workcell.prediction.method, *REFERENCE_METHODS]
    return list(dict.fromkeys(chosen))


def evaluate_workcell(
    workcell: Workcell,
    host: PluginHost,
    methods: Sequence[str] | None = None,
    progress: Callable[[str], RunProgress | None] | None = None,
) -> dict[str, Any]:
    """Judge each method on the workcell's data; JSON-compatible report. ``progress``
    gives each method's run its progress bar (or None), by a label."""
    from reachflow.run import Run, RunOptions

    report: dict[str, Any] = {"workcell": workcell.name, "methods": {}}
    for method in methods_to_compare(workcell, methods):
        run = Run(
            workcell,
            host,
            RunOptions(
                method=method, use_library_file=False, use_outputs=False, use_robot=False,
                progress=progress(f"eval {method}") if progress is not None else None,
            ),
        )
        summary = run.execute()
        assert run.judge is not None
        figures = run.judge.figures()
        figures["duration_s"] = summary["duration_s"]
        report["methods"][method] = figures
    return report


BAD_CALLS_SHOWN = 20
"""Bad calls listed per method in the text report; ``--json`` has every reach."""


def bad_calls(figures: dict[str, Any]) -> list[str]:
    """One line per late, wrong or false-stop reach, with the times to jump to.

    The times are the run's clock, the timeline ``t`` of a session saved by the ``rerun``
    output (``reachflow view SESSION.rrd``): the window runs from the last sample in the
    origin to the first in the target, where the judge looked at the predictions.
    """
    lines = []
    for record in figures.get("records", []):
        kinds = []
        if record["verdict"] == "late":
            kinds.append("late")
        if record["wrong"]:
            kinds.append("wrong")
        if record["verdict"] == "false_stop":
            kinds.append("false stop")
        if not kinds:
            continue
        named = ", ".join(dict.fromkeys(str(p) for p in record["predicted"] if p)) or "nothing"
        reach = f"{record['origin']} -> {record['target']}"
        lines.append(
            f"  {'+'.join(kinds):<12} {reach:<18} "
            f"t {record['t_leave']:.2f}-{record['t_enter']:.2f} s  predicted: {named}"
        )
    return lines


def _cell(value: Any, fmt: str) -> str:
    """One cell of the table: ``fmt`` applied, '-' for no value."""
    return f"{'-' if value is None else fmt.format(value):>14}"


def _oracle_line(report: dict[str, Any]) -> list[str]:
    """The oracle's figures, for scale under the methods' (the same for every method:
    they come from the track)."""
    oracle = next(iter(report["methods"].values()), {}).get("oracle")
    if not oracle or oracle.get("in_time_rate") is None:
        return []
    shown = ("in_time_rate", "median_lead_s")  # the oracle has no other column
    cells = [
        _cell(oracle[key], fmt) if key in shown else f"{'':>14}" for key, _, fmt in TABLE_COLUMNS
    ]
    return [
        f"{'oracle':<16}" + "".join(cells) + "   (names the target once the hand is "
        f"{100 * oracle['distance_m']:g} cm from its rest point: for scale)"
    ]


def format_evaluation(report: dict[str, Any]) -> str:
    """A plain table: one row per method; then each method's bad calls with their times."""
    header = f"{'method':<16}" + "".join(f"{label:>14}" for _, label, _ in TABLE_COLUMNS)
    lines = [f"workcell: {report['workcell']}", header]
    for method, figures in report["methods"].items():
        cells = [_cell(figures.get(key), fmt) for key, _, fmt in TABLE_COLUMNS]
        lines.append(f"{method:<16}" + "".join(cells))
    lines.extend(_oracle_line(report))
    for method, figures in report["methods"].items():
        calls = bad_calls(figures)
        if not calls:
            continue
        lines.append(f"\n{method}: {len(calls)} late, wrong or false-stop reaches "
                     "(times on the run's clock, the timeline t of `reachflow view`):")
        lines.extend(calls[:BAD_CALLS_SHOWN])
        if len(calls) > BAD_CALLS_SHOWN:
            lines.append(f"  ... {len(calls) - BAD_CALLS_SHOWN} more (--json lists every reach)")
    return "\n".join(lines)
