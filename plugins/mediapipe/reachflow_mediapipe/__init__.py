"""reachflow-mediapipe: the ``mediapipe-pose`` pose model, registered through reachflow's hooks.

Installed like any third-party plugin (entry point ``mediapipe`` in the ``reachflow``
group). Importing this module is cheap: mediapipe itself is imported only when a
workcell's pose model is opened.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.api import Component
from reachflow_mediapipe.keypoints import BLAZEPOSE_LANDMARKS, KEYPOINT_NAMES
from reachflow_mediapipe.model import MediapipePose, PoseSettings

__version__ = "0.1.0"

__all__ = [
    "BLAZEPOSE_LANDMARKS",
    "KEYPOINT_NAMES",
    "MediapipePose",
    "PoseSettings",
    "__version__",
    "reachflow_component_types",
]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The mediapipe plugin adds one pose model type, ``mediapipe-pose``."""
    return [MediapipePose]
