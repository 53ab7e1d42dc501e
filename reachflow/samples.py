"""The unit of data every source ends up producing: one hand position at one time."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class HandSample:
    """One observation of the tracked hand.

    ``t`` is seconds on the run's clock (for a replay, the file's time). ``position`` is
    ``(x, y, z)`` in metres in the workcell frame, or ``None`` when the sensor lost the
    hand: a lost sample is still an observation, because "no data" must be able to pause
    the robot.
    """

    t: float
    position: tuple[float, float, float] | None
    confidence: float = 1.0

    @property
    def lost(self) -> bool:
        return self.position is None
