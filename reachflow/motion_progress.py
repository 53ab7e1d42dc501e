"""How far the robot is along its motion, from the targets it reports.

The conflict judge needs the waypoints still ahead (for the remaining sweep) and the
joint state the arm left last (where a retreat goes). Backends report only the waypoint
they head for now, so this follows those reports along the motion's waypoint list.
"""

from __future__ import annotations

from collections.abc import Sequence


def waypoints_ahead(waypoints: Sequence[str], resting_at: str | None) -> list[str]:
    """The waypoints a motion still has to reach from ``resting_at``: leading ones where
    the arm already stands are passed at once (the backends skip them)."""
    ahead = list(waypoints)
    while ahead and ahead[0] == resting_at:
        ahead.pop(0)
    return ahead


class MotionProgress:
    """The waypoints ahead of the arm and the joint state it came from."""

    def __init__(self) -> None:
        self.ahead: list[str] = []
        self.came_from: str | None = None

    def start(self, waypoints: Sequence[str], resting_at: str | None) -> None:
        """A motion starts from ``resting_at``."""
        self.ahead = waypoints_ahead(waypoints, resting_at)
        self.came_from = resting_at

    def heading_for(self, target: str | None) -> None:
        """The backend reports it heads for ``target``: every waypoint before it is behind."""
        if target is None or target not in self.ahead:
            return
        while self.ahead and self.ahead[0] != target:
            self.came_from = self.ahead.pop(0)

    def retreating_to(self, joint_state: str) -> None:
        """A retreat to ``joint_state``: the waypoints ahead stay ahead (the job resumes
        there), and once back the arm will have come from ``joint_state``."""
        self.came_from = joint_state

    def finished(self) -> None:
        if self.ahead:
            self.came_from = self.ahead[-1]
        self.ahead = []
