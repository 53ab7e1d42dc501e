"""Helpers for the timeline-plot tests: the bench workcell of tests/test_cli.py, and a
``timeline-plot`` output on a simulated clock for feeding hand-written events."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from reachflow_plot import TimelinePlot

from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, Event
from reachflow.host import load_host
from reachflow.testing import write_bench_workcell
from reachflow.workcell import load_workcell
from reachflow.workcell.model import Workcell


def write_workcell(folder: Path, outputs: str = "", name: str = "bench.yaml") -> Path:
    """The bench workcell with an ``outputs:`` block (YAML text, indented list items)."""
    return write_bench_workcell(folder, outputs=outputs, name=name)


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
