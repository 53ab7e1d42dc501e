"""reachflow-replay: the ``replay`` sensor type, registered through reachflow's hooks.

Installed like any third-party plugin (entry point ``replay`` in the ``reachflow``
group). Importing this module is cheap: it defines classes and imports nothing heavy.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.api import Component
from reachflow_replay.source import ReplaySource

__version__ = "0.1.0"

__all__ = ["ReplaySource", "__version__", "reachflow_component_types"]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The replay plugin adds one sensor type, ``replay``."""
    return [ReplaySource]
