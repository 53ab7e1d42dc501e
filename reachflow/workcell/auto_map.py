"""``critical_map: auto``: the map derived from the robot's geometry, during validation.

Resolved here, before the reference checks and the run, so everything downstream (the
quality-control task's slot areas, the hold policy, ``reachflow validate``'s report)
sees plain names, and a robot type that cannot derive it is a located error rather than
a surprise at run time. Written entries win over derived ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from reachflow.workcell.component_types import ComponentBlock
from reachflow.workcell.errors import Diagnostic, format_key_path
from reachflow.workcell.model import ReactionConfig
from reachflow.workcell.yaml_loader import Locations

AUTO = "auto"


def resolve_auto_critical_map(
    data: dict[str, Any], blocks: Sequence[ComponentBlock], locations: Locations, file: str
) -> list[Diagnostic]:
    """Replace ``critical_map: auto`` (or ``auto: true`` in a mapping) in ``data`` by the
    derived entries; errors when the workcell's robot cannot derive them."""
    written = data.get("critical_map")
    if written == AUTO:
        written = {AUTO: True}
    if not isinstance(written, dict) or AUTO not in written:
        return []
    wanted = written.pop(AUTO)
    data["critical_map"] = written
    if not wanted:
        return []
    path = ("critical_map",)
    pos = locations.value(path)

    def error(message: str) -> list[Diagnostic]:
        return [Diagnostic(file, pos.line, pos.col, format_key_path(path), message)]

    robot = next((b for b in blocks if b.kind == "robot"), None)
    if robot is None:
        return error("`auto` derives the map from the robot's geometry, but the workcell has "
                     "no robot; add `robot:` or write the map (critical_map: {STATE: AREA})")
    options = {k: v for k, v in robot.block.items() if k != "type"}
    surface = robot.cls.surface_for(options)
    if surface is None:
        return error(f"robot type '{robot.block['type']}' does not know its arm's geometry, so "
                     "`auto` cannot derive the map; use a robot type that does (pybullet) "
                     "or write the map (critical_map: {STATE: AREA})")
    from reachflow.sweep import SweepModel, auto_critical_map
    from reachflow.workcell.build import build_areas

    critical = [a for a in build_areas(data) if a.critical]
    margin = ReactionConfig.from_options(data.get("reactions") or {}).margin_m
    joint_states = {
        name: q for name, q in (data.get("joint_states") or {}).items()
        if name not in written and len(q) == 6
    }
    if critical and joint_states:
        derived = auto_critical_map(SweepModel(surface, critical), joint_states, margin)
        written.update(derived)
    return []
