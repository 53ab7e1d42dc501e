# reachflow_walkthrough/__init__.py
"""reachflow-walkthrough: one plugin of each kind, the example of docs/plugins.md.

The entry point ``walk`` names this module (``walk-heading`` names heading.py). reachflow
imports it every time it starts, so it imports only the small modules below: numpy at
most, never a simulator.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.api import Component
from reachflow_walkthrough.operator import WalkOperator
from reachflow_walkthrough.output import WalkStops
from reachflow_walkthrough.robot import WalkRobot
from reachflow_walkthrough.sensor import WalkBetween

__version__ = "0.1.0"


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The types this plugin adds; each says its kind, so one list holds them all."""
    return [WalkBetween, WalkRobot, WalkStops, WalkOperator]
