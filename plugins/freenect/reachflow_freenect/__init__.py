"""reachflow-freenect: the ``kinect`` sensor type (Kinect v1 through libfreenect).

Installed like any third-party plugin (entry point ``freenect`` in the ``reachflow``
group). Importing this module is cheap: the binding, and with it libfreenect, is loaded
only when a workcell's sensor is opened.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.api import Component
from reachflow_freenect.source import KinectSource

__version__ = "0.1.0"

__all__ = ["KinectSource", "__version__", "reachflow_component_types"]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The freenect plugin adds one sensor type, ``kinect``."""
    return [KinectSource]
