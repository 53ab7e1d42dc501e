"""Helpers for testing reachflow and plugins for it, with nothing but the core installed.

:data:`BENCH_WORKCELL` is a small workcell that runs anywhere in about a second: the
built-in simulated operator (14 reaches, about 31 s of data) at a bench with one
neutral and two critical areas, the kinematic robot and the cycle task. Tests change
it by replacing whole lines (the sensor line, ``prediction:``) or by appending an
``outputs:`` block with :func:`write_bench_workcell`.
"""

from __future__ import annotations

from pathlib import Path

BENCH_SENSOR = "sensor: {type: simulated-operator, seed: 3, reaches: 14}"

BENCH_WORKCELL = f"""\
reachflow: 1
name: bench
{BENCH_SENSOR}
areas:
  N:  {{center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}}
  Q1: {{center: [0.80, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}}
  Q2: {{center: [0.80, 0.40, 0.80], radius: 0.08, height: 0.10, critical: true}}
prediction: {{library: motions.npz}}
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
task: {{type: cycle, resume_after_s: 0.5}}
"""
"""Line 6 is Q1, line 15 is motion ``to_q1``: tests of located errors count on it."""


def write_bench_workcell(
    folder: Path, *, outputs: str = "", sensor: str | None = None, name: str = "bench.yaml"
) -> Path:
    """Write :data:`BENCH_WORKCELL` into ``folder``; ``outputs`` is YAML text of list
    items (``"  - {type: event-log, path: run.jsonl}\\n"``), ``sensor`` a whole
    replacement for the sensor line."""
    text = BENCH_WORKCELL if sensor is None else BENCH_WORKCELL.replace(BENCH_SENSOR, sensor)
    if outputs:
        text += f"outputs:\n{outputs}"
    path = Path(folder) / name
    path.write_text(text)
    return path
