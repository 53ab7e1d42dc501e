"""The validated workcell, as the run graph consumes it.

:func:`reachflow.workcell.load_workcell` produces a :class:`Workcell` only after every
validation phase passed, so code downstream never re-checks what the file said.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from reachflow.geometry import Area
from reachflow.separation import SeparationSettings
from reachflow.settings import Settings, option

FORMAT_VERSION = 1


@dataclass(frozen=True)
class ComponentConfig:
    """One ``{type: ..., options...}`` block of the workcell."""

    type: str
    options: dict[str, Any]
    yaml_path: str
    """Where it sits in the file: ``sensor``, ``outputs[0]`` …"""


class TrackingConfig(Settings):
    """The workcell's ``tracking:`` (thesis 4.3.2); its schema is the core file's, which
    tests/test_core_settings.py keeps equal to this declaration."""

    ttl_s: float = option(
        1.5,
        exclusive_minimum=0,
        description="Time-to-live of a hand position, in seconds: older positions are "
        "forgotten.",
    )
    max_motion_s: float = option(
        3.0,
        exclusive_minimum=0,
        description="Motion timeout, in seconds: a hand that left an area and entered no "
        "other within this long starts from an unknown area (that motion is not learnt; "
        "its prediction goes on).",
    )
    min_distance_m: float = option(
        0.08,
        exclusive_minimum=0,
        description="Distance the hand travels from where its reach started before "
        "predictions start, in metres: from the last sample in the area it left or, for a "
        "method that sees departures (fused), from where the hand rested in it.",
    )
    hand_lost_s: float = option(
        0.5,
        exclusive_minimum=0,
        description="Seconds without a hand position after which perception counts as lost "
        "and the robot pauses.",
    )
    workspace_m: float = option(
        5.0,
        exclusive_minimum=0,
        description="Plausible workspace: a hand position farther than this from the "
        "workcell origin along any axis (or not finite), in metres, is a sensor fault and "
        "counts as lost, with one warning event per run of such samples.",
    )
    jump_m: float = option(
        0.02,
        minimum=0,
        description="A hand sample this far from where the hand's track is heading, in "
        "metres, plus three times the track's mean miss (the sensor's own scatter) and 1 m/s "
        "for the time since the track's last sample, jumped off it: it is held back, and "
        "dropped as a sensor error when the track comes back (a pose model's gross errors "
        "come in runs that move with the hand). 0 turns the check off.",
    )
    jump_hold_s: float = option(
        0.5,
        minimum=0,
        description="Jumped samples that follow one another for this long, in seconds, are "
        "the hand after all: the track moves to them.",
    )


class ReactionConfig(Settings):
    """The workcell's ``reactions:``: how the supervisor answers a conflict once the arm's
    geometry is known (a robot that provides ``RobotGeometry``); its schema is the core
    file's, which tests/test_core_settings.py keeps equal to this declaration."""

    geometry: bool = option(
        True,
        description="Judge conflicts from the arm's geometry when the robot provides it; "
        "false keeps the thesis' rule (pause when the target joint state's area is held).",
    )
    margin_m: float = option(
        0.10,
        minimum=0,
        description="Clearance from the arm's surface to a held key-area below which the "
        "arm is in conflict with it, in metres (also what `critical_map: auto` maps by).",
    )
    slow_margin_m: float = option(
        0.25,
        minimum=0,
        description="A predicted reach to an area the arm's remaining path passes closer "
        "than this (but not within margin_m) slows the robot instead of stopping it, metres.",
    )
    slow_speed: float = option(
        0.5,
        exclusive_minimum=0,
        maximum=1.0,
        description="Fraction of its speed the robot moves at while slowed for a reach.",
    )
    retreat: bool = option(
        False,
        description="Yield: an arm that cannot stop before it meets the held area backs off "
        "along the path it came by, to the joint state before, instead of pausing there. "
        "Off by default: on the PyBullet demo it added contacts (docs/collaboration.md).",
    )
    pause_probability: float = option(
        0.0,
        minimum=0,
        maximum=1.0,
        description="Hold an area while the predictor's calibrated probability that the "
        "hand goes there is at least this (a prediction event is emitted whenever an area "
        "crosses it), besides the named target; 0: only the named target is held (the "
        "thesis).",
    )


class TaskCommon(Settings):
    """The option every ``task:`` takes because the core reads it (the dispatcher's resume
    timer), not the task; the core file's schema declares it under ``task``."""

    resume_after_s: float = option(
        1.0,
        minimum=0,
        description="Seconds after the last prediction of the robot's target area before a "
        "paused robot resumes (RESUME_T).",
    )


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
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    prediction: PredictionConfig = PredictionConfig()
    pose_model: ComponentConfig | None = None
    localizer: dict[str, Any] | None = None
    frame: dict[str, Any] | None = None
    robot: ComponentConfig | None = None
    joint_states: dict[str, tuple[float, ...]] = field(default_factory=dict)
    motions: dict[str, tuple[str, ...]] = field(default_factory=dict)
    critical_map: dict[str, str | None] = field(default_factory=dict)
    """Joint state to the area it reaches into; ``critical_map: auto`` is resolved from
    the robot's geometry during validation, so this always holds names."""
    reactions: ReactionConfig = field(default_factory=ReactionConfig)
    task: ComponentConfig | None = None
    resume_after_s: float = TaskCommon.resume_after_s
    outputs: tuple[ComponentConfig, ...] = ()
    guard: SeparationSettings | None = None
    """The distance guard (``guard: distance``), beside prediction; None: no guard."""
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
