"""reachflow-ur: the ``ur-rtde`` robot type and ``reachflow teach joints``.

Installed like any third-party plugin (entry point ``ur`` in the ``reachflow`` group).
Importing this module is cheap: ur_rtde and ruamel.yaml are imported only when a
workcell uses the robot or the teach command runs.

reachflow is not a safety function, and neither is this plugin: it pauses or slows a
program early and smoothly, on top of the robot's own safety system.
"""

from __future__ import annotations

import argparse

from reachflow import hookimpl
from reachflow.api import Component, Workcell, WorkcellProblem
from reachflow_ur.robot import UrRobot

__version__ = "0.1.0"

__all__ = [
    "UrRobot",
    "__version__",
    "reachflow_add_commands",
    "reachflow_check_workcell",
    "reachflow_component_types",
]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """One robot type, ``ur-rtde``."""
    return [UrRobot]


@hookimpl
def reachflow_check_workcell(workcell: Workcell) -> list[WorkcellProblem]:
    """A UR workcell's task must suit the robot's mode (see reachflow_ur.checks)."""
    from reachflow_ur.checks import check_workcell

    return check_workcell(workcell, UrRobot.type_name)


@hookimpl
def reachflow_add_commands(subparsers: argparse._SubParsersAction) -> None:
    """``reachflow teach joints WORKCELL NAME``."""
    from reachflow_ur.teach import add_teach_commands

    add_teach_commands(subparsers)
