"""The validated workcell, as the run graph consumes it.

:func:`reachflow.workcell.load_workcell` produces a :class:`Workcell` only after every
validation phase passed, so code downstream never re-checks what the file said.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from reachflow.geometry import Area

FORMAT_VERSION = 1


@dataclass(frozen=True)
class ComponentConfig:
    """One ``{type: ..., options...}`` block of the workcell."""

    type: str
    options: dict[str, Any]
    yaml_path: str
    """Where it sits in the file: ``sensor``, ``outputs[0]`` …"""


@dataclass(frozen=True)
class TrackingConfig:
    ttl_s: float = 1.5
    max_motion_s: float = 3.0
    min_distance_m: float = 0.08
    hand_lost_s: float = 0.5
    """Hand data missing for this long counts as perception lost: the robot pauses."""


@dataclass(frozen=True)
class PredictionConfig:
    library: Path | None = None
    learn: str = "online"
    method: str = "fused"
    options: dict[str, Any] = field(default_factory=dict)
    """Method-specific tuning (``margin``, ``delta`` …); see docs/prediction.md."""


@dataclass(frozen=True)
class Workcell:
    path: Path | None
    name: str
    sensor: ComponentConfig
    areas: dict[str, Area]
    tracking: TrackingConfig = TrackingConfig()
    prediction: PredictionConfig = PredictionConfig()
    pose_model: ComponentConfig | None = None
    localizer: dict[str, Any] | None = None
    frame: dict[str, Any] | None = None
    robot: ComponentConfig | None = None
    joint_states: dict[str, tuple[float, ...]] = field(default_factory=dict)
    motions: dict[str, tuple[str, ...]] = field(default_factory=dict)
    critical_map: dict[str, str | None] = field(default_factory=dict)
    task: ComponentConfig | None = None
    resume_after_s: float = 1.0
    outputs: tuple[ComponentConfig, ...] = ()
    data: dict[str, Any] = field(default_factory=dict)
    """The whole file as plain data, for plugins that read their own top-level keys."""

    @property
    def folder(self) -> Path:
        return self.path.parent if self.path is not None else Path.cwd()

    def resolve(self, path: str | Path) -> Path:
        """Relative paths resolve against the workcell file's folder."""
        p = Path(path).expanduser()
        return p if p.is_absolute() else (self.folder / p)

    @property
    def critical_areas(self) -> list[str]:
        return [name for name, area in self.areas.items() if area.critical]

    @property
    def predicts_only(self) -> bool:
        return self.robot is None
