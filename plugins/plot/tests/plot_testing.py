"""Helpers for the timeline-plot tests: the bench workcell of tests/test_cli.py, and a
``timeline-plot`` output on a simulated clock for feeding hand-written events."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from reachflow_plot import TimelinePlot

from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, Event
from reachflow.host import load_host
from reachflow.workcell import load_workcell
from reachflow.workcell.model import Workcell

WORKCELL = """\
reachflow: 1
name: cli-bench
sensor: {type: simulated-operator, seed: 3, reaches: 14}
areas:
  N:  {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  Q1: {center: [0.80, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}
  Q2: {center: [0.80, 0.40, 0.80], radius: 0.08, height: 0.10, critical: true}
prediction: {library: motions.npz}
robot: {type: kinematic, speed: 1.0}
joint_states:
  home: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  q1:   [-0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
  q2:   [0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
motions:
  to_q1: [home, q1]
  back1: [q1, home]
  to_q2: [home, q2]
  back2: [q2, home]
critical_map: {q1: Q1, q2: Q2}
task: {type: cycle, resume_after_s: 0.5}
"""
"""Three areas (N neutral; Q1, Q2 critical), 14 simulated reaches (about 29 s)."""


def write_workcell(folder: Path, outputs: str = "", name: str = "bench.yaml") -> Path:
    """The bench workcell with an ``outputs:`` block (YAML text, indented list items)."""
    path = folder / name
    path.write_text(WORKCELL + (f"outputs:\n{outputs}" if outputs else ""))
    return path


def bench_workcell(folder: Path) -> Workcell:
    return load_workcell(write_workcell(folder), load_host())


def plot_output(folder: Path, **options: Any) -> TimelinePlot:
    """A ``timeline-plot`` output of the bench workcell in ``folder``, not yet opened."""
    clock = SimulatedClock()

    def emit(type: str, **fields: Any) -> Event:
        return {"t": clock.now(), "type": type, **fields}

    context = ComponentContext(bench_workcell(folder), clock, emit, "outputs[0]")
    return TimelinePlot({"path": "plot.png", **options}, context)


def rgb(hex_colour: str) -> tuple[float, float, float]:
    value = hex_colour.lstrip("#")
    return tuple(int(value[i : i + 2], 16) / 255 for i in (0, 2, 4))  # type: ignore[return-value]


def has_colour(image: Any, hex_colour: str, tolerance: float = 1.5 / 255) -> bool:
    """Whether any pixel of an RGB(A) image (floats 0..1) has this colour."""
    import numpy as np

    target = np.array(rgb(hex_colour))
    return bool((np.abs(image[..., :3] - target) <= tolerance).all(axis=-1).any())
