"""A replay gives the same events at full speed as paced to real time (one clock)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.simulate import simulate_for_workcell, write_csv
from reachflow.testing import write_bench_workcell
from reachflow.workcell import load_workcell

REPLAY = (
    "sensor: {{type: replay, positions: session.csv, realtime: {realtime}, "
    "start_s: {start}, end_s: {end}}}"
)


def run(folder: Path, realtime: bool, start: float, end: float) -> list[dict]:
    sensor = REPLAY.format(realtime=str(realtime).lower(), start=start, end=end)
    path = write_bench_workcell(folder, sensor=sensor, name=f"wc-{realtime}.yaml")
    # no library file: the second run must not start from what the first one learnt
    path.write_text(path.read_text().replace("prediction: {library: motions.npz}\n", ""))
    host = load_host()
    log = folder / f"events-{realtime}.jsonl"
    Run(load_workcell(path, host), host, RunOptions(event_logs=[log])).execute()
    return [json.loads(line) for line in log.read_text().splitlines()]


def test_paced_and_unpaced_replays_emit_identical_events(tmp_path: Path):
    # A session whose first reaches are learnt at full speed; then a 1.5 s stretch is
    # replayed both ways, with the robot moving, pausing and resuming on the clock.
    workcell = load_workcell(write_bench_workcell(tmp_path), load_host())
    session = simulate_for_workcell(workcell, reaches=12, seed=5)
    write_csv(tmp_path / "session.csv", session)
    start = float(session.times[0]) + 8.0
    fast = run(tmp_path, False, start, start + 1.5)
    begun = time.monotonic()
    paced = run(tmp_path, True, start, start + 1.5)
    assert time.monotonic() - begun >= 1.4  # it really was paced
    assert fast == paced
    kinds = {e["type"] for e in fast}
    assert {"area", "robot", "summary"} <= kinds
