"""The ``rerun`` output's cost per hand sample, on the run's thread and in the sink.

Figures printed, all in the same process and run:

- the run's thread, per ``reachflow_event(hand)``: a plain reference (append the event
  to a list: the floor of any output that buffers), the built-in ``event-log`` with
  ``hands: true`` (the output users already run on every sample), and the ``rerun``
  output in its live mode (``when_full: drop``: hand off and return), with the share it
  dropped because its worker could not keep up with a loop that does nothing else;
- the whole cost per sample when nothing may be dropped (``when_full: wait``): in a
  replay's batches of 256 events, what bounds a replay's speed; in a live run's batches
  of 0.1 s, the share of a core the worker takes at 30 Hz;
- a 10-minute positions replay through the whole run graph (demo workcell, prediction
  only) without outputs, with the event log, and with the rerun output saving a session:
  real-time factor (best of two) and the output's cost per sample over no outputs.

Run: ``python benchmarks/bench_rerun.py`` (``make bench`` runs every benchmark).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from bench_replay import make_session, workcell_text

from reachflow.builtins.event_log import EventLog
from reachflow.clock import SimulatedClock, WallClock
from reachflow.components import ComponentContext
from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.workcell import load_workcell

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = 100_000
REPLAY_S = 600.0


def hand_events(n: int) -> list[dict[str, Any]]:
    """Events as the tracker emits them: 30 Hz, every 40th sample lost."""
    events = []
    for i in range(n):
        lost = i % 40 == 39
        position = None if lost else [0.3 + 1e-5 * i % 0.5, 0.01 * (i % 7), 0.8]
        events.append({"t": i / 30, "type": "hand", "position": position,
                       "confidence": 0.0 if lost else 1.0})
    return events


def per_event_us(output: Any, events: list[dict[str, Any]]) -> float:
    hook = output.reachflow_event
    start = time.perf_counter()
    for event in events:
        hook(event)
    return (time.perf_counter() - start) / len(events) * 1e6


class PlainReference:
    """The floor: keep the event, nothing else."""

    def __init__(self) -> None:
        self.kept: list[dict[str, Any]] = []

    def reachflow_event(self, event: dict[str, Any]) -> None:
        self.kept.append(event)


def rerun_output(folder: Path, workcell: Any, clock: Any, when_full: str) -> Any:
    from reachflow_rerun import RerunOutput

    context = ComponentContext(workcell, clock, lambda *a, **k: {}, "outputs[0]")
    return RerunOutput({"save": str(folder / f"{when_full}.rrd"), "when_full": when_full},
                       context)


def main() -> None:
    host = load_host()
    events = hand_events(SAMPLES)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        workcell = load_workcell(ROOT / "workcells" / "demo.yaml", host)
        print(f"run's thread, per hand sample ({SAMPLES} samples at 30 Hz):")
        reference = per_event_us(PlainReference(), events)
        print(f"  {'plain reference (list append)':<44} {reference:7.2f} us")

        log = EventLog({"path": str(folder / "run.jsonl"), "hands": True},
                       ComponentContext(workcell, SimulatedClock(), lambda *a, **k: {},
                                        "outputs[0]"))
        log.open()
        log.start()
        cost = per_event_us(log, events)
        log.close()
        print(f"  {'event-log, hands: true':<44} {cost:7.2f} us")

        live = rerun_output(folder, workcell, WallClock(), "drop")
        live.open()
        live.start()
        cost = per_event_us(live, events)
        handoff = live.handoff
        start = time.perf_counter()
        live.close()
        tail = time.perf_counter() - start
        dropped = handoff.dropped.get("hand", 0)
        print(f"  {'rerun, live (when_full: drop)':<44} {cost:7.2f} us  "
              f"({cost - reference:+.2f} us over the reference; dropped {dropped} = "
              f"{dropped / SAMPLES:.0%} of a loop that does nothing else; close {tail:.2f} s)")

        for label, clock, n in (
            ("rerun, replay (when_full: wait)", SimulatedClock(), SAMPLES),
            ("rerun, live batches, waiting", WallClock(), SAMPLES // 10),
        ):
            waiting = rerun_output(folder, workcell, clock, "wait")
            waiting.open()
            waiting.start()
            start = time.perf_counter()
            run_thread = per_event_us(waiting, events[:n])
            waiting.close()
            whole = (time.perf_counter() - start) / n * 1e6
            print(f"  {label:<44} {run_thread:7.2f} us on the run's thread; {whole:.2f} us "
                  f"per sample until written ({1e6 / whole:,.0f} samples/s, "
                  f"{whole * 30 / 1e4:.2f} % of a core at 30 Hz)")

        print(f"\n{REPLAY_S / 60:.0f}-minute replay, demo workcell, prediction only:")
        csv_path, duration = make_session(folder, workcell.areas, REPLAY_S)
        plain = workcell_text("demo.yaml", csv_path, robot=False)
        rows = (
            ("no outputs", plain, False),
            ("event-log, hands: true", plain.replace(
                "outputs: []", "outputs:\n  - {type: event-log, path: run.jsonl, hands: true}"),
             True),
            ("rerun, save: session.rrd", plain.replace(
                "outputs: []", "outputs:\n  - {type: rerun, save: session.rrd}"), True),
        )
        base = None
        for label, text, outputs in rows:
            path = folder / "replay.yaml"
            path.write_text(text)
            run_workcell = load_workcell(path, host)
            wall = float("inf")
            for _ in range(2):  # best of two: the machine is shared
                start = time.perf_counter()
                summary = Run(run_workcell, host, RunOptions(use_library_file=False,
                                                             use_outputs=outputs)).execute()
                wall = min(wall, time.perf_counter() - start)
            base = wall if base is None else base
            extra = (wall - base) / summary["samples"] * 1e6
            print(f"  {label:<44} {wall:7.2f} s  {duration / wall:6.0f}x real time  "
                  f"{extra:+7.1f} us/sample over no outputs")


if __name__ == "__main__":
    main()
