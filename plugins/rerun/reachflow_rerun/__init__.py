"""reachflow-rerun: the ``rerun`` output type and the ``reachflow view`` command.

Installed like any third-party plugin (entry point ``rerun`` in the ``reachflow``
group). Importing this module is cheap: Rerun is imported only when a workcell opens a
``rerun`` output, or when ``reachflow view`` runs.
"""

from __future__ import annotations

from typing import Any

from reachflow import hookimpl
from reachflow.api import Component
from reachflow_rerun.output import RerunOutput
from reachflow_rerun.view import add_view_command

__version__ = "0.1.0"

__all__ = ["RerunOutput", "__version__", "reachflow_add_commands", "reachflow_component_types"]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The rerun plugin adds one output type, ``rerun``."""
    return [RerunOutput]


@hookimpl
def reachflow_add_commands(subparsers: Any) -> None:
    """``reachflow view SESSION.rrd``: open a saved session in Rerun's viewer."""
    add_view_command(subparsers)
