"""reachflow-plot: the ``timeline-plot`` output type, registered through reachflow's hooks.

Installed like any third-party plugin (entry point ``plot`` in the ``reachflow`` group).
Importing this module is cheap: matplotlib is imported only when a workcell opens a
``timeline-plot`` output.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.api import Component
from reachflow_plot.output import TimelinePlot

__version__ = "0.1.0"

__all__ = ["TimelinePlot", "__version__", "reachflow_component_types"]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The plot plugin adds one output type, ``timeline-plot``."""
    return [TimelinePlot]
