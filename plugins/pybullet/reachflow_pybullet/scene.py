"""The service the ``pybullet`` robot offers beyond a plain robot scene: its PyBullet
client, so that a simulated camera renders the very scene the arm and the hand are in."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from reachflow.api import RobotScene


@runtime_checkable
class PyBulletScene(RobotScene, Protocol):
    """A :class:`~reachflow.services.RobotScene` simulated in PyBullet."""

    @property
    def client(self) -> int:
        """The PyBullet physics client of the scene (-1 before the robot is open)."""
        ...

    def sync(self) -> None:
        """Bring the scene to this instant (the arm's joints, its tool) before rendering."""
        ...
