"""reachflow-replay: the ``replay`` sensor type, registered through reachflow's hooks.

Installed like any third-party plugin (entry point ``replay`` in the ``reachflow``
group). Importing this module is cheap: it defines classes and imports nothing heavy.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.api import Component, WorkcellProblem
from reachflow_replay.checks import missing_recordings
from reachflow_replay.source import ReplaySource

__version__ = "0.1.0"

__all__ = [
    "ReplaySource", "__version__", "reachflow_check_workcell", "reachflow_component_types"
]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The replay plugin adds one sensor type, ``replay``."""
    return [ReplaySource]


@hookimpl
def reachflow_check_workcell(workcell: object) -> list[WorkcellProblem]:
    """A warning when the recording a replay names does not exist (checks.py)."""
    return missing_recordings(workcell)
