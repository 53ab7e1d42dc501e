"""reachflow-zenoh: a workcell over Eclipse Zenoh.

- ``reachflow publish WORKCELL``: the sensing stream on a key (:mod:`.publish`);
- sensor type ``zenoh``: a run fed from that key (:mod:`.sensor`);
- output type ``zenoh``: every event on ``<prefix>/<workcell>/events/<type>`` (:mod:`.output`);
- ``reachflow monitor``: a live, read-only web page of many workcells (:mod:`.monitor`).

Installed like any third-party plugin (entry point ``zenoh`` in the ``reachflow``
group). Importing this module is cheap: zenoh, starlette and uvicorn are imported only
when a component opens or a command runs.
"""

from __future__ import annotations

from typing import Any

from reachflow import hookimpl
from reachflow.api import Component, Workcell, WorkcellProblem
from reachflow_zenoh.checks import name_problems
from reachflow_zenoh.output import ZenohOutput
from reachflow_zenoh.sensor import ZenohSource

__version__ = "0.1.0"

__all__ = [
    "ZenohOutput", "ZenohSource", "__version__", "reachflow_add_commands",
    "reachflow_check_workcell", "reachflow_component_types",
]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """A sensor type and an output type, both named ``zenoh``."""
    return [ZenohSource, ZenohOutput]


@hookimpl
def reachflow_check_workcell(workcell: Workcell) -> list[WorkcellProblem]:
    """A workcell name that cannot be part of a Zenoh key is refused (checks.py)."""
    return name_problems(workcell)


@hookimpl
def reachflow_add_commands(subparsers: Any) -> None:
    """``reachflow publish`` and ``reachflow monitor``."""
    from reachflow_zenoh.monitor.command import add_monitor_command
    from reachflow_zenoh.publish import add_publish_command

    add_publish_command(subparsers)
    add_monitor_command(subparsers)
