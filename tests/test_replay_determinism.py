"""A replay gives the same events at full speed as paced to real time (one clock)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.simulate import simulate_for_workcell, write_csv
from reachflow.workcell import load_workcell

WORKCELL = """\
reachflow: 1
sensor:
  {{type: replay, positions: session.csv, realtime: {realtime}, start_s: {start}, end_s: {end}}}
areas:
  N:  {{center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}}
  Q1: {{center: [0.80, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}}
  Q2: {{center: [0.80, 0.40, 0.80], radius: 0.08, height: 0.10, critical: true}}
robot: {{type: kinematic, speed: 1.0}}
joint_states:
  home: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  q1:   [-0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
  q2:   [0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
motions:
  to_q1: [home, q1]
  back1: [q1, home]
  to_q2: [home, q2]
  back2: [q2, home]
critical_map: {{q1: Q1, q2: Q2}}
task: {{type: cycle, resume_after_s: 0.3}}
"""


def run(folder: Path, realtime: bool, start: float, end: float) -> list[dict]:
    path = folder / f"wc-{realtime}.yaml"
    path.write_text(WORKCELL.format(realtime=str(realtime).lower(), start=start, end=end))
    host = load_host()
    log = folder / f"events-{realtime}.jsonl"
    Run(load_workcell(path, host), host, RunOptions(event_logs=[log])).execute()
    return [json.loads(line) for line in log.read_text().splitlines()]


def test_paced_and_unpaced_replays_emit_identical_events(tmp_path: Path):
    # A session whose first reaches are learnt at full speed; then a 1.5 s stretch is
    # replayed both ways, with the robot moving, pausing and resuming on the clock.
    (tmp_path / "probe.yaml").write_text(WORKCELL.format(realtime="false", start=0, end=1e9))
    workcell = load_workcell(tmp_path / "probe.yaml", load_host())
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
