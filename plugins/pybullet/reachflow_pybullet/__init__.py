"""reachflow-pybullet: the ``pybullet`` robot, ``pybullet-operator`` and ``pybullet-camera``
sensor types.

Both are registered through reachflow's hooks.

Installed like any third-party plugin (entry point ``pybullet`` in the ``reachflow``
group). Importing this module is cheap: pybullet itself is imported only when a workcell
opens a ``pybullet`` robot.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.api import Component
from reachflow_pybullet.camera_sensor import PyBulletCamera
from reachflow_pybullet.operator import PyBulletOperator
from reachflow_pybullet.robot import PyBulletRobot

__version__ = "0.1.0"

__all__ = [
    "PyBulletCamera",
    "PyBulletOperator",
    "PyBulletRobot",
    "__version__",
    "reachflow_component_types",
]


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """The pybullet plugin adds the robot type ``pybullet`` and the sensor types
    ``pybullet-operator`` (a simulated operator sharing the robot's scene) and
    ``pybullet-camera`` (a simulated Kinect watching it)."""
    return [PyBulletRobot, PyBulletOperator, PyBulletCamera]
