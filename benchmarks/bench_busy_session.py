"""A busy operator: a 20-minute, 30 Hz session with a reach every two seconds (issue 13).

The one-hour session of ``bench_replay.py`` has few reaches; at a real bench an operator
reaches every 2-3 s, and every completed reach is learnt from (a fit on each of a
class's first reaches, then a refit every ``adapt_every``). This replays such a session
through the whole run graph and prints:

- wall time and real-time factor of the default method, and of the thesis method on the
  same session in the same run, and their ratio (goals: >= 15x faster than the thesis,
  >= 200x real time);
- the longest sample-path stall and its p99: the time between the sensor delivering a
  sample and the run having its decision (tracker, predictor, events, supervisor all
  done), measured on every sample. A replay waits for the learner when a reach begins
  (that keeps it deterministic), so its figure includes the waits; the session with 30
  classes is also run with the learner as a live run has it (never waited for), at full
  speed, and paced ten times faster than recorded (samples 3.3 ms apart), with the fits
  in the learner's child process (`--fits process`) and on its thread (the default):
  goal <= 5 ms
  with 25 classes while learning goes on. The plain loop paced the same way, over the
  same samples, gives the machine's own stalls (a busy 2-core machine preempts any
  process for a few milliseconds now and then);
- resident memory over the run, sampled every 5000 events, and the child's (goal: flat);
- fits, and the time they took where they ran.

Sessions are generated at bench time into a temporary folder (seeded, deterministic).
Run: ``python benchmarks/bench_busy_session.py`` (``make bench`` runs every benchmark).
"""

from __future__ import annotations

import csv
import statistics
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bench_replay import rss_mb

from reachflow import hookimpl
from reachflow.geometry import area_containing
from reachflow.graph import RunGraph, RunOptions
from reachflow.host import PluginHost, load_host
from reachflow.samples import HandSample
from reachflow.simulate import simulate_session, write_csv
from reachflow.workcell import load_workcell

SESSION_S = 20 * 60.0
SEED = 13
SEVEN_CLASSES = ["N", "Right", "N", "Middle", "N", "Left", "N", "Right", "Middle"]
"""Repeated: N->Right, Right->N, N->Middle, Middle->N, N->Left, Left->N, Right->Middle."""

THREE_CRITICAL = """\
reachflow: 1
name: busy-three-critical
sensor: {type: replay, positions: session.csv}
areas:
  N:      {center: [0.300, 0.000, 0.80], radius: 0.08, height: 0.10}
  Right:  {center: [0.721, -0.354, 0.80], radius: 0.08, height: 0.10, critical: true}
  Middle: {center: [0.850, 0.000, 0.80], radius: 0.08, height: 0.10, critical: true}
  Left:   {center: [0.721, 0.354, 0.80], radius: 0.08, height: 0.10, critical: true}
tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.08}
prediction: {method: fused, library: motions.npz}
"""

SIX_AREAS = """\
reachflow: 1
name: busy-six-areas
sensor: {type: replay, positions: session.csv}
areas:
  N:      {center: [0.300, 0.000, 0.80], radius: 0.07, height: 0.10}
  M:      {center: [0.450, 0.300, 0.80], radius: 0.07, height: 0.10}
  A:      {center: [0.721, -0.354, 0.80], radius: 0.07, height: 0.10, critical: true}
  B:      {center: [0.850, 0.000, 0.80], radius: 0.07, height: 0.10, critical: true}
  C:      {center: [0.721, 0.354, 0.80], radius: 0.07, height: 0.10, critical: true}
  D:      {center: [0.500, -0.300, 0.80], radius: 0.07, height: 0.10}
tracking: {ttl_s: 1.5, max_motion_s: 3.0, min_distance_m: 0.08}
prediction: {method: fused, library: motions.npz}
"""
"""Six areas visited in random order: all 30 ordered pairs become classes (>= 25)."""


@dataclass
class SampleTimer:
    """Time from the sensor delivering each sample to the run having its decision.

    Wraps the run's hand stream: the clock starts when a sample is handed to the run
    and stops when the run asks for the next one, i.e. when the timers up to the
    sample, the tracker, the predictor and every event's subscribers are done with it.
    With ``pace`` the samples are delivered as a sensor would, ``pace`` times faster
    than recorded (the wait is not timed): the learner then has the gaps between
    samples, as live.
    """

    pace: float | None = None
    latencies: list[float] = field(default_factory=list)

    def wrap(self, samples: Iterator[HandSample | None]) -> Iterator[HandSample | None]:
        origin: tuple[float, float] | None = None
        for sample in samples:
            if self.pace is not None and sample is not None:
                if origin is None:
                    origin = (time.perf_counter(), sample.t)
                due = origin[0] + (sample.t - origin[1]) / self.pace
                time.sleep(max(0.0, due - time.perf_counter()))
            start = time.perf_counter()
            yield sample
            self.latencies.append(time.perf_counter() - start)


def plain_reference(
    folder: Path, host: PluginHost, *, pace: float | None = None, end_s: float | None = None
) -> tuple[float, list[float]]:
    """The floor, and the machine's own jitter: parse the CSV and find the area of every
    sample (no framework), timing each sample as the run's samples are timed, paced as
    the run (``pace``, ``end_s``) when asked."""
    areas = list(load_workcell(folder / "workcell.yaml", host).areas.values())
    timer = SampleTimer(pace)
    start = time.perf_counter()
    for sample in timer.wrap(_csv_samples(folder / "session.csv", end_s)):
        if sample is not None and sample.position is not None:
            area_containing(areas, sample.position)
    return time.perf_counter() - start, timer.latencies


def _csv_samples(path: Path, end_s: float | None) -> Iterator[HandSample]:
    with path.open(newline="") as f:
        rows = csv.reader(f)
        next(rows)
        for t, x, y, z in rows:
            if end_s is not None and float(t) > end_s:
                return
            position = (float(x), float(y), float(z)) if x else None
            yield HandSample(float(t), position)


class ChildMemory:
    """Resident memory of the run's process and of the learner's child, every
    ``MEMORY_EVERY`` events (the child's is 0 while there is none)."""

    def __init__(self) -> None:
        self.samples: list[float] = []
        self.child: list[float] = []
        self.learner: Any = None
        self._count = 0

    @hookimpl
    def reachflow_event(self, event: dict) -> None:
        self._count += 1
        if self._count % MEMORY_EVERY:
            return
        self.samples.append(rss_mb())
        pid = self.learner.process_id if self.learner is not None else None
        self.child.append(_rss_of(pid) if pid is not None else 0.0)


MEMORY_EVERY = 5000
"""Events between two memory samples (a busy 20-minute session has about 40 000)."""


def _rss_of(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


@dataclass
class Result:
    wall_s: float
    summary: dict[str, Any]
    latencies: list[float]
    fits: list[float]
    rss: tuple[float, float, float]
    """Resident memory: at the start of the run, at its end, the peak seen, MB."""
    rss_series: list[float]
    """Resident memory every ``MEMORY_EVERY`` events, MB."""
    child_peak: float
    """The learner's child process's largest resident memory seen, MB (0: none)."""


def make_session(folder: Path, host: PluginHost, text: str, sequence: Any) -> float:
    """Write ``session.csv`` (>= 20 minutes, 30 Hz) and ``workcell.yaml`` into ``folder``."""
    (folder / "workcell.yaml").write_text(text)
    areas = load_workcell(folder / "workcell.yaml", host).areas
    reaches = 560
    while True:
        session = simulate_session(areas, reaches, rng=SEED, sequence=sequence)
        duration = float(session.times[-1] - session.times[0])
        if duration >= SESSION_S:
            break
        reaches = int(reaches * SESSION_S / duration) + 10
    write_csv(folder / "session.csv", session)
    return duration


def replay(
    folder: Path,
    host: PluginHost,
    method: str,
    *,
    live_learner: bool,
    pace: float | None = None,
    end_s: float | None = None,
    process: bool = False,
) -> Result:
    """One run of the folder's workcell, from an empty library, timed sample by sample
    (``end_s``: only the session's first seconds). ``process``: the fits in the
    learner's child process, not on its thread (the default)."""
    library = folder / "motions.npz"
    library.unlink(missing_ok=True)
    path = folder / "workcell.yaml"
    if end_s is not None:
        path = folder / "first.yaml"
        text = (folder / "workcell.yaml").read_text()
        first = f"positions: session.csv, end_s: {end_s}}}"
        path.write_text(text.replace("positions: session.csv}", first))
    workcell = load_workcell(path, host)
    sampler = ChildMemory()
    timer = SampleTimer(pace)
    start_rss = rss_mb()
    start = time.perf_counter()
    with RunGraph(
        workcell,
        host,
        RunOptions(
            method=method, use_outputs=False, observers=[sampler], learner_process=process
        ),
    ) as graph:
        graph.build()
        assert graph.learner is not None and graph.predictor is not None
        graph.learner.in_step = not live_learner
        sampler.learner = graph.learner
        stream_samples = graph.stream.samples
        graph.stream.samples = lambda: timer.wrap(stream_samples())  # type: ignore[method-assign]
        summary = graph.run()
        fits = graph.learner.fit_seconds
    wall = time.perf_counter() - start
    end_rss = rss_mb()
    peak = max([start_rss, end_rss, *sampler.samples])
    return Result(
        wall,
        dict(summary),
        timer.latencies,
        fits,
        (start_rss, end_rss, peak),
        list(sampler.samples),
        max(sampler.child, default=0.0),
    )


def stalls(latencies: list[float]) -> str:
    longest, p99 = max(latencies), _p99(latencies)
    return f"stall max {1e3 * longest:6.1f} ms (p99 {1e3 * p99:.2f} ms, {len(latencies)} samples)"


def describe(label: str, result: Result, duration: float) -> None:
    s = result.summary
    fit_note = (
        f"{len(result.fits)} fits, {sum(result.fits):.1f} s fitting "
        f"(median {1e3 * statistics.median(result.fits):.0f} ms)"
        if result.fits
        else "no fits"
    )
    child = f", learner's child {result.child_peak:.0f} MB" if result.child_peak else ""
    print(
        f"{label:<48} {result.wall_s:7.2f} s  {duration / result.wall_s:6.0f}x real time  "
        f"{stalls(result.latencies)}"
    )
    series = " ".join(f"{v:.0f}" for v in result.rss_series)
    print(
        f"{'':<48} RSS start {result.rss[0]:.0f} / end {result.rss[1]:.0f} / peak "
        f"{result.rss[2]:.0f} MB, over the run: {series or '-'} MB{child}"
    )
    print(
        f"{'':<48} {s['reaches']} reaches, {s['library_classes']} classes, {fit_note}; "
        f"in time {s['in_time_rate']:.1%}, wrong {s['wrong_rate']:.1%}, "
        f"median lead {s['median_lead_s']} s"
    )


PACE = 10.0
"""The paced runs deliver samples ten times faster than recorded (3.3 ms apart)."""
PACED_S = 300.0
"""... over the session's first five minutes, where every class is still being learnt."""


def main() -> None:
    host = load_host()
    with tempfile.TemporaryDirectory() as tmp:
        busy, wide = Path(tmp) / "busy", Path(tmp) / "wide"
        busy.mkdir()
        wide.mkdir()
        duration = make_session(busy, host, THREE_CRITICAL, SEVEN_CLASSES)
        print(f"session: {duration / 60:.1f} min at 30 Hz, three critical areas")
        ref, ref_latencies = plain_reference(busy, host)
        print(
            f"{'plain reference loop (csv + areas)':<48} {ref:7.2f} s  "
            f"{duration / ref:6.0f}x real time  {stalls(ref_latencies)}"
        )
        fused = replay(busy, host, "fused", live_learner=False)
        describe("fused (default), replay", fused, duration)
        thesis = replay(busy, host, "thesis", live_learner=False)
        describe("thesis as written, replay", thesis, duration)
        ratio = thesis.wall_s / fused.wall_s
        print(
            f"fused {fused.wall_s:.2f} s, thesis {thesis.wall_s:.2f} s in the same run: "
            f"{ratio:.1f}x faster (goal >= 15x); {duration / fused.wall_s:.0f}x real time "
            "(goal >= 200x)"
        )
        wide_s = make_session(wide, host, SIX_AREAS, "random")
        print(f"session: {wide_s / 60:.1f} min at 30 Hz, six areas in random order")
        wide_replay = replay(wide, host, "fused", live_learner=False)
        describe("fused, 30 classes, replay", wide_replay, wide_s)
        full = replay(wide, host, "fused", live_learner=True)
        describe("fused, 30 classes, learner beside, full speed", full, wide_s)
        paced = {
            where: replay(
                wide, host, "fused", live_learner=True, pace=PACE, end_s=PACED_S,
                process=where == "child process",
            )
            for where in ("child process", "thread")
        }
        for where, result in paced.items():
            describe(f"fused, 30 classes, paced {PACE:g}x, fits in {where}", result, PACED_S)
        _, jitter = plain_reference(wide, host, pace=PACE, end_s=PACED_S)
        print(f"{f'plain reference loop, paced {PACE:g}x':<48} {'':>31}{stalls(jitter)}")
        best = paced["child process"]
        print(
            f"longest stall with {best.summary['library_classes']} classes while learning, "
            f"samples {1e3 / 30 / PACE:.1f} ms apart: {1e3 * max(best.latencies):.1f} ms "
            f"(p99 {1e3 * _p99(best.latencies):.2f} ms) with the fits in the child, "
            f"{1e3 * max(paced['thread'].latencies):.1f} ms on the thread (goal <= 5 ms); "
            f"the plain loop's own longest: {1e3 * max(jitter):.1f} ms"
        )


def _p99(latencies: list[float]) -> float:
    ordered = sorted(latencies)
    return ordered[int(0.99 * (len(ordered) - 1))]


if __name__ == "__main__":
    sys.exit(main())
