"""Phase 5 (part): a workcell's ``guard:`` has an arm it can measure and slow.

The distance guard reads the arm's surface from the robot's
:class:`~reachflow.services.RobotGeometry` and slows it with ``set_speed_scale``; a
robot type that offers neither makes the guard useless, so it is a located error at
``guard`` before anything opens, naming the types that would do.
"""

from __future__ import annotations

from typing import Any

from reachflow.components import Robot
from reachflow.services import RobotGeometry
from reachflow.workcell.component_types import ComponentBlock
from reachflow.workcell.errors import Diagnostic
from reachflow.workcell.yaml_loader import Locations


def guard_robot_problem(robot: type | Robot | None) -> str | None:
    """Why the distance guard cannot work with this robot type, or None when it can.

    Given a robot itself rather than its type, its own ``supports_speed_scale`` decides
    (a backend may scale its speed in one of its modes only)."""
    if robot is None:
        return "the distance guard needs a robot to slow and stop: add `robot:`"
    cls = robot if isinstance(robot, type) else type(robot)
    name = getattr(cls, "type_name", cls.__name__)
    if RobotGeometry not in getattr(cls, "provides", ()):
        return (
            f"the distance guard needs the arm's geometry (RobotGeometry), which robot type "
            f"{name} does not provide; use a robot that does (pybullet, ur-rtde)"
        )
    if not (issubclass(cls, Robot) and robot.supports_speed_scale):
        return f"the distance guard slows the robot, and robot type {name} cannot scale its speed"
    return None


def check_guard(
    data: dict[str, Any], blocks: list[ComponentBlock], locations: Locations, file: str
) -> list[Diagnostic]:
    if data.get("guard") is None:
        return []
    robot = next((b.cls for b in blocks if b.kind == "robot"), None)
    problem = guard_robot_problem(robot)
    if problem is None:
        return []
    pos = locations.key(("guard",))
    return [Diagnostic(file, pos.line, pos.col, "guard", problem)]
