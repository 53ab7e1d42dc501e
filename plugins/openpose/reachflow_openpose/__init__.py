"""reachflow-openpose: the ``openpose`` pose model type, registered through reachflow's hooks.

Installed like any third-party plugin (entry point ``openpose`` in the ``reachflow``
group). Importing this package is cheap: torch is imported only when a workcell that
uses ``openpose`` opens it.

Modules: :mod:`network` (the CMU body network in plain torch), :mod:`weights` (loading
without full pickles), :mod:`geometry` (resize and padding, original pixels ↔ network
input), :mod:`inference` (a frame through network and decoder), :mod:`decode` (peaks,
PAF connections, people), :mod:`model` (the component).
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.api import Component
from reachflow_openpose.model import OpenPoseModel

__version__ = "0.1.0"

__all__ = ["OpenPoseModel", "__version__", "reachflow_component_types"]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The openpose plugin adds one pose model type, ``openpose``."""
    return [OpenPoseModel]
