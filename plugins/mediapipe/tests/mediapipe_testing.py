"""Helpers for the mediapipe-pose tests: a component built as the run builds it."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from reachflow_mediapipe import MediapipePose

from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext
from reachflow.workcell.model import ComponentConfig, Workcell


def make_model(**options: Any) -> MediapipePose:
    """A ``mediapipe-pose`` component with these options, not yet opened."""
    workcell = Workcell(
        path=Path("/nonexistent/bench.yaml"),
        name="bench",
        sensor=ComponentConfig("replay", {"frames": "recording"}, "sensor"),
        areas={},
        pose_model=ComponentConfig("mediapipe-pose", dict(options), "pose_model"),
    )
    context = ComponentContext(
        workcell=workcell, clock=SimulatedClock(), emit=lambda *a, **k: {}, yaml_path="pose_model"
    )
    return MediapipePose(options, context)


@contextmanager
def opened_model(**options: Any) -> Iterator[MediapipePose]:
    """An opened model, closed afterwards also when the test fails."""
    model = make_model(**options)
    model.open()
    try:
        yield model
    finally:
        model.close()
