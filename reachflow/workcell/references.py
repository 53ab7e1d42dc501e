"""Phases 5 and 6: names that refer to other entries, and checks across components.

The schema can say a motion is a list of strings; only here can it be said that
``qc1_inn`` is no joint state (did you mean ``qc1_in``?), that a critical map points at
an area the robot can never be stopped for, or that a joint state has five angles for a
six-joint robot. Phase 6 finds what is legal but probably unintended (warnings).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from reachflow.components import Source
from reachflow.geometry import Area
from reachflow.workcell.component_types import ComponentBlock
from reachflow.workcell.errors import (
    WARNING,
    Diagnostic,
    KeyPath,
    did_you_mean,
    format_key_path,
)
from reachflow.workcell.yaml_loader import Locations

DEFAULT_JOINT_COUNT = 6


class _Reporter:
    def __init__(self, locations: Locations, file: str) -> None:
        self.locations = locations
        self.file = file
        self.found: list[Diagnostic] = []

    def __call__(
        self, path: KeyPath, message: str, *, at_key: bool = False, severity: str = "error"
    ) -> None:
        pos = self.locations.key(path) if at_key else self.locations.value(path)
        self.found.append(
            Diagnostic(self.file, pos.line, pos.col, format_key_path(path), message, severity)
        )


def check_references(
    data: dict[str, Any], joint_count: int, locations: Locations, file: str
) -> list[Diagnostic]:
    """Errors for motions and critical-map entries that name nothing, critical-map areas
    that are not critical, and joint states with the wrong number of angles."""
    report = _Reporter(locations, file)
    joint_states: dict[str, list[float]] = data.get("joint_states") or {}
    areas: dict[str, dict[str, Any]] = data.get("areas") or {}
    robot = data.get("robot") or {}
    robot_name = f"robot type '{robot['type']}'" if "type" in robot else "a robot"

    for name, angles in joint_states.items():
        if len(angles) != joint_count:
            report(
                ("joint_states", name),
                f"has {len(angles)} joint angles; {robot_name} has {joint_count} joints "
                f"(write {joint_count} angles in radians, one per joint)",
            )

    for motion, waypoints in (data.get("motions") or {}).items():
        for index, state in enumerate(waypoints):
            if state not in joint_states:
                report(("motions", motion, index), _unknown_joint_state(state, joint_states))

    for state, area in (data.get("critical_map") or {}).items():
        if state not in joint_states:
            report(("critical_map", state), _unknown_joint_state(state, joint_states), at_key=True)
        if area is None:
            continue
        if area not in areas:
            critical = [n for n, a in areas.items() if a.get("critical")]
            hint = did_you_mean(area, critical) or did_you_mean(area, areas)
            separator = " " if hint else "; "
            report(
                ("critical_map", state),
                f"unknown area '{area}'{hint}{separator}critical areas: "
                f"{', '.join(critical) or 'none'}",
            )
        elif not areas[area].get("critical", False):
            report(
                ("critical_map", state),
                f"area '{area}' is not critical, so the robot would never be paused for it; "
                f"add 'critical: true' to areas.{area}, or map '{state}' to null",
            )
    return report.found


def check_perception(
    data: dict[str, Any], blocks: Sequence[ComponentBlock], locations: Locations, file: str
) -> list[Diagnostic]:
    """A sensor that yields RGB-D frames needs a ``pose_model``; one that yields
    positions makes ``pose_model`` and ``localizer`` unused (a warning, not an error)."""
    report = _Reporter(locations, file)
    sensor = next((b for b in blocks if b.kind == "sensor"), None)
    if sensor is None or not issubclass(sensor.cls, Source):
        return []
    options = {k: v for k, v in sensor.block.items() if k != "type"}
    produces = sensor.cls.produces_for(options)
    if produces == "frames" and "pose_model" not in data:
        report(
            ("sensor", "type"),
            f"sensor type '{sensor.block['type']}' with these options yields RGB-D frames, "
            "so the workcell needs a `pose_model:` to find the hand in them (add e.g. "
            "`pose_model: {type: mediapipe-pose}`; `reachflow plugins` lists the installed "
            "pose models)",
        )
    if produces == "positions":
        for key in ("pose_model", "localizer"):
            if key in data:
                report(
                    (key,),
                    f"is not used: sensor type '{sensor.block['type']}' yields hand "
                    "positions directly (remove it, or use a sensor that yields frames)",
                    at_key=True,
                    severity=WARNING,
                )
    return report.found


def check_across(
    data: dict[str, Any], areas: list[Area], locations: Locations, file: str
) -> list[Diagnostic]:
    """Warnings: overlapping areas (a point in both counts as in the first), and critical
    areas no joint state of a robot workcell reaches into (predicting them never pauses
    the robot)."""
    report = _Reporter(locations, file)
    for j, later in enumerate(areas):
        for earlier in areas[:j]:
            if later.overlaps(earlier):
                report(
                    ("areas", later.name),
                    f"area '{later.name}' overlaps area '{earlier.name}' (centres "
                    f"{later.horizontal_distance(earlier):.3f} m apart, radii "
                    f"{earlier.radius:g} + {later.radius:g} m); a hand in both counts as "
                    f"in '{earlier.name}': move or shrink one of them",
                    at_key=True,
                    severity=WARNING,
                )
    if data.get("robot") is not None:
        mapped = {a for a in (data.get("critical_map") or {}).values() if a is not None}
        for area in areas:
            if area.critical and area.name not in mapped:
                report(
                    ("areas", area.name),
                    f"critical area '{area.name}' is not the target of any joint state in "
                    "critical_map, so predicting it never pauses the robot; map the joint "
                    f"state that reaches into it: critical_map: {{<joint state>: {area.name}}}",
                    at_key=True,
                    severity=WARNING,
                )
    return report.found


def _unknown_joint_state(name: str, joint_states: dict[str, Any]) -> str:
    if not joint_states:
        return f"unknown joint state '{name}'; the workcell has no joint_states: add them"
    hint = did_you_mean(name, joint_states)
    if hint:
        return f"unknown joint state '{name}'{hint}"
    return f"unknown joint state '{name}'; joint states: {', '.join(joint_states)}"
