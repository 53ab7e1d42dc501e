"""reachflow-can: the ``can-signals`` output type, registered through reachflow's hooks.

Installed like any third-party plugin (entry point ``can`` in the ``reachflow`` group).
Importing this module is cheap: python-can is imported only when a workcell opens a
``can-signals`` output.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.api import Component
from reachflow_can.output import CanSignals

__version__ = "0.1.0"

__all__ = ["CanSignals", "__version__", "reachflow_component_types"]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The CAN plugin adds one output type, ``can-signals``."""
    return [CanSignals]
