"""Replay speed and memory: a one-hour positions session through the whole run graph.

Figures printed:
- real-time factor of ``reachflow run`` on a 1-hour, 10–30 Hz session, prediction-only and
  with the kinematic robot and the quality-control task (goal: >= 200x real time),
  without the workcell's outputs (the plot is not the replay);
- resident memory sampled during the run (goal: < 200 MB and flat);
- the same file through a plain reference loop (csv parsing + area membership, no
  framework), so the cost of the framework is visible in the same run.

Run: ``python benchmarks/bench_replay.py`` (``make bench`` runs every benchmark).
"""

from __future__ import annotations

import csv
import tempfile
import time
from pathlib import Path

from reachflow import hookimpl
from reachflow.geometry import area_containing
from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.simulate import simulate_session, write_csv
from reachflow.workcell import load_workcell

ROOT = Path(__file__).resolve().parents[1]
SESSION_S = 3600.0


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


class MemorySampler:
    """An in-process plugin: samples resident memory every 20 000 events."""

    def __init__(self) -> None:
        self.samples: list[float] = []
        self._count = 0

    @hookimpl
    def reachflow_event(self, event: dict) -> None:
        self._count += 1
        if self._count % 20_000 == 0:
            self.samples.append(rss_mb())


def make_session(folder: Path, areas, seconds: float = SESSION_S) -> tuple[Path, float]:
    """A simulated operator's session of at least ``seconds`` (an hour), as a CSV."""
    reaches = max(1, int(1600 * seconds / SESSION_S))
    session = simulate_session(areas, reaches, rng=11)
    while session.times[-1] - session.times[0] < seconds:
        reaches = int(reaches * 1.2)
        session = simulate_session(areas, reaches, rng=11)
    path = write_csv(folder / "hour.csv", session)
    return path, float(session.times[-1] - session.times[0])


def plain_reference(path: Path, areas) -> float:
    """The floor: parse the CSV and find the area of every sample, nothing else."""
    start = time.perf_counter()
    current = None
    changes = 0
    with path.open(newline="") as f:
        rows = csv.reader(f)
        next(rows)
        for _t, x, y, z in rows:
            if not x:
                continue
            area = area_containing(areas, (float(x), float(y), float(z)))
            if area is not current:
                changes += 1
                current = area
    return time.perf_counter() - start


def workcell_text(base: str, csv_path: Path, robot: bool) -> str:
    text = (ROOT / "workcells" / base).read_text()
    text = text.replace(
        "sensor: {type: replay, positions: demo-session.csv}",
        f"sensor: {{type: replay, positions: {csv_path}}}",
    )
    text = text.replace("library: ../out/demo/motions.npz", "library: motions.npz")
    if not robot:
        cut = text.index("\nrobot:")
        text = text[:cut] + "\noutputs: []\n"
    return text


def main() -> None:
    host = load_host()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        base = load_workcell(ROOT / "workcells" / "demo.yaml", host)
        csv_path, duration = make_session(folder, base.areas)
        print(
            f"session: {duration / 60:.1f} min of operator time, "
            f"{csv_path.stat().st_size / 1e6:.1f} MB CSV"
        )
        areas = list(base.areas.values())
        ref = plain_reference(csv_path, areas)
        print(
            f"{'plain reference loop (csv + areas)':<44} {ref:7.2f} s  "
            f"{duration / ref:8.0f}x real time"
        )
        for label, robot in (
            ("reachflow run, prediction only", False),
            ("reachflow run, robot + QC task", True),
        ):
            path = folder / f"{label.split()[-1]}.yaml"
            path.write_text(workcell_text("demo.yaml", csv_path, robot))
            workcell = load_workcell(path, host)
            sampler = MemorySampler()
            before = rss_mb()
            start = time.perf_counter()
            summary = Run(
                workcell, host, RunOptions(
                    use_library_file=False, use_outputs=False, observers=[sampler]
                ),
            ).execute()
            wall = time.perf_counter() - start
            mem = sampler.samples or [rss_mb()]
            print(
                f"{label:<44} {wall:7.2f} s  {duration / wall:8.0f}x real time  "
                f"RSS {before:.0f} -> max {max(mem):.0f} MB "
                f"(first {mem[0]:.0f}, last {mem[-1]:.0f}); "
                f"{summary['reaches']} reaches, in time {summary['in_time_rate']:.1%}"
            )


if __name__ == "__main__":
    main()
