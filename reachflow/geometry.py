"""Key-areas: vertical cylinders in the workcell frame (thesis 4.3.2)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Area:
    """A key-area: centre ``C``, radius ``R``, height offset ``Z`` (the allowed |z - Cz|).

    A point P is inside when its horizontal distance to C is at most R and |Pz - Cz| <= Z.
    ``critical`` areas are ones the robot can reach into too.
    """

    name: str
    center: tuple[float, float, float]
    radius: float
    height: float
    critical: bool = False

    def contains(self, point: Sequence[float]) -> bool:
        dx = point[0] - self.center[0]
        dy = point[1] - self.center[1]
        return dx * dx + dy * dy <= self.radius * self.radius and abs(
            point[2] - self.center[2]
        ) <= self.height

    def horizontal_distance(self, other: Area) -> float:
        return math.hypot(self.center[0] - other.center[0], self.center[1] - other.center[1])

    def overlaps(self, other: Area) -> bool:
        """True when the two cylinders share volume, so a point could be in both."""
        return self.horizontal_distance(other) < self.radius + other.radius and abs(
            self.center[2] - other.center[2]
        ) < self.height + other.height


def area_containing(areas: Iterable[Area], point: Sequence[float]) -> Area | None:
    """The first area (in workcell order) that contains ``point``, or None."""
    for area in areas:
        if area.contains(point):
            return area
    return None
