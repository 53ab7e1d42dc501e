"""Build the :class:`Workcell` dataclass from data that passed every validation phase.

Nothing here checks anything: it converts (lists to tuples, ints to floats), fills
defaults, and separates what the core owns from a component's own options (the task's
``resume_after_s``), so the run graph never re-reads the raw file.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from typing import Any

from reachflow.geometry import Area
from reachflow.perception.localize import LocalizerOptions
from reachflow.separation import SeparationSettings
from reachflow.workcell.errors import format_key_path
from reachflow.workcell.model import (
    ComponentConfig,
    PredictionConfig,
    ReactionConfig,
    TaskCommon,
    TrackingConfig,
    Workcell,
)

CORE_TASK_OPTIONS = tuple(f.key for f in TaskCommon.fields())
"""Task options the core reads itself; the task component does not receive them."""


def build_areas(data: dict[str, Any]) -> list[Area]:
    """The file's areas as :class:`Area`, in file order."""
    return [
        Area(
            name=name,
            center=(float(spec["center"][0]), float(spec["center"][1]), float(spec["center"][2])),
            radius=float(spec["radius"]),
            height=float(spec["height"]),
            critical=bool(spec.get("critical", False)),
        )
        for name, spec in data["areas"].items()
    ]


def build_workcell(data: dict[str, Any], path: Path | None) -> Workcell:
    """A :class:`Workcell` from validated data; ``path`` is the file it came from."""
    task_block = data.get("task") or {}
    common = TaskCommon.from_options(
        {k: v for k, v in task_block.items() if k in CORE_TASK_OPTIONS}
    )
    workcell = Workcell(
        path=path,
        name=str(data.get("name") or (path.stem if path is not None else "workcell")),
        sensor=_component(data["sensor"], ("sensor",)),
        areas={area.name: area for area in build_areas(data)},
        tracking=_tracking(data.get("tracking") or {}),
        prediction=_prediction(data.get("prediction") or {}),
        pose_model=_optional_component(data, "pose_model"),
        localizer=_localizer(data.get("localizer")),
        frame=_frame(data.get("frame")),
        robot=_optional_component(data, "robot"),
        joint_states={
            name: tuple(float(a) for a in angles)
            for name, angles in (data.get("joint_states") or {}).items()
        },
        motions={
            name: tuple(str(s) for s in states)
            for name, states in (data.get("motions") or {}).items()
        },
        critical_map=dict(data.get("critical_map") or {}),
        reactions=ReactionConfig.from_options(data.get("reactions") or {}),
        task=_optional_component(data, "task", drop=CORE_TASK_OPTIONS),
        resume_after_s=common.resume_after_s,
        outputs=tuple(
            _component(block, ("outputs", i)) for i, block in enumerate(data.get("outputs") or [])
        ),
        guard=build_guard(data.get("guard")),
        data=copy.deepcopy(data),
    )
    library = (data.get("prediction") or {}).get("library")
    if library is not None:
        prediction = dataclasses.replace(workcell.prediction, library=workcell.resolve(library))
        workcell = dataclasses.replace(workcell, prediction=prediction)
    return workcell


def build_guard(spec: Any) -> SeparationSettings | None:
    """``guard: distance`` (every default) or ``guard: {type: distance, ...}``."""
    if spec is None:
        return None
    if isinstance(spec, str):
        return SeparationSettings()
    return SeparationSettings.from_options(spec)


def _component(
    block: dict[str, Any], path: tuple[str | int, ...], drop: tuple[str, ...] = ()
) -> ComponentConfig:
    options = {k: copy.deepcopy(v) for k, v in block.items() if k != "type" and k not in drop}
    return ComponentConfig(type=block["type"], options=options, yaml_path=format_key_path(path))


def _optional_component(
    data: dict[str, Any], key: str, drop: tuple[str, ...] = ()
) -> ComponentConfig | None:
    block = data.get(key)
    return _component(block, (key,), drop) if block is not None else None


def _tracking(spec: dict[str, Any]) -> TrackingConfig:
    return TrackingConfig.from_options(spec)


def _prediction(spec: dict[str, Any]) -> PredictionConfig:
    defaults = PredictionConfig()
    return PredictionConfig(
        library=None,  # resolved against the file's folder once the Workcell exists
        learn=spec.get("learn", defaults.learn),
        method=spec.get("method", defaults.method),
        options=copy.deepcopy(spec.get("options") or {}),
    )


def _localizer(spec: dict[str, Any] | None) -> dict[str, Any] | None:
    """With defaults filled in: ``method`` fov, and the Kinect's fields of view for fov."""
    if spec is None:
        return None
    result = copy.deepcopy(spec)
    result.setdefault("method", LocalizerOptions.method)
    if result["method"] == "fov":
        result["fov_deg"] = [float(v) for v in result.get("fov_deg", LocalizerOptions.fov_deg)]
    return result


def _frame(spec: dict[str, Any] | None) -> dict[str, Any] | None:
    """With defaults filled in: a missing position or rotation is zero."""
    if spec is None:
        return None
    return {
        "sensor_position": [float(v) for v in spec.get("sensor_position", (0.0, 0.0, 0.0))],
        "sensor_rpy_deg": [float(v) for v in spec.get("sensor_rpy_deg", (0.0, 0.0, 0.0))],
    }
