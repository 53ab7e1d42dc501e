"""Which joint state a pendant program is heading for.

The dispatcher pauses the robot when the operator reaches into the area of the robot's
*current target*. Under a pendant program reachflow did not plan the motion, so the
target is read in one of two ways:

- **Register** (``target_register: N``): the pendant program writes the index of the
  joint state it is about to move to (0-based, in the workcell's ``joint_states`` order)
  into output int register N before each move, and -1 when it heads for none. Exact,
  and works for any motion type.
- **Matching** (default): the joint state the arm is moving *towards*. A ``movej``
  between taught joint states is a straight line in joint space, so the joint velocity
  points at the target: the state whose direction from the current joints makes the
  smallest angle with the velocity wins (the nearest of those within a hair of the best,
  when several lie on one line). While the arm stands still the last target is kept: an
  arm resting at a pose still occupies that pose's area.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from reachflow_ur.rtde_state import RtdeSample

NO_TARGET = -1
"""The register value meaning 'not heading for any joint state'."""

_SAME_ANGLE = 1e-3
"""Candidates whose cosine is within this of the best one lie on the same line."""


class RegisterTargets:
    """Target = ``joint_states[register]``; -1 is none; other values are reported once."""

    def __init__(self, names: Sequence[str], warn: Callable[[str], None]) -> None:
        self._names = list(names)
        self._warn = warn
        self._reported: set[int] = set()

    def update(self, sample: RtdeSample) -> str | None:
        value = sample.register
        if value is None or value == NO_TARGET:
            return None
        if 0 <= value < len(self._names):
            return self._names[value]
        if value not in self._reported:
            self._reported.add(value)
            self._warn(
                f"the target register holds {value}, but there are only {len(self._names)} "
                f"joint states (0–{len(self._names) - 1}, or -1 for none): check the pendant "
                "program's write_output_integer_register values"
            )
        return None


class MatchedTargets:
    """Target = the joint state the joint velocity points at (see the module docstring)."""

    def __init__(
        self,
        joint_states: Mapping[str, Sequence[float]],
        *,
        min_cos: float = 0.95,
        min_speed_rad_s: float = 0.02,
        arrived_rad: float = 0.01,
    ) -> None:
        self._names = list(joint_states)
        self._poses = np.asarray([list(q) for q in joint_states.values()], dtype=float)
        self._min_cos = min_cos
        self._min_speed = min_speed_rad_s
        self._arrived = arrived_rad
        self._target: str | None = None

    @property
    def target(self) -> str | None:
        return self._target

    def update(self, sample: RtdeSample) -> str | None:
        q = np.asarray(sample.q, dtype=float)
        qd = np.asarray(sample.qd, dtype=float)
        if q.shape != self._poses.shape[1:]:
            return self._target
        speed = float(np.linalg.norm(qd))
        if speed < self._min_speed:
            if self._target is None:
                self._target = self._resting_at(q)
            return self._target
        self._target = self._heading_for(q, qd / speed)
        return self._target

    def _resting_at(self, q: np.ndarray) -> str | None:
        """At start, an arm standing at a joint state counts as heading there."""
        distances = np.max(np.abs(self._poses - q), axis=1)
        best = int(np.argmin(distances))
        return self._names[best] if distances[best] <= self._arrived else None

    def _heading_for(self, q: np.ndarray, direction: np.ndarray) -> str | None:
        offsets = self._poses - q
        lengths = np.linalg.norm(offsets, axis=1)
        ahead = lengths > self._arrived  # a pose it is leaving or has reached is not ahead
        if not ahead.any():
            return self._target
        cosines = np.full(len(self._names), -math.inf)
        cosines[ahead] = offsets[ahead] @ direction / lengths[ahead]
        best = float(cosines.max())
        if best < self._min_cos:
            if self._target is not None and not ahead[self._names.index(self._target)]:
                return self._target  # the last hair of the move onto its target
            return None  # moving, but not along a straight line to any taught pose
        on_line = np.flatnonzero(cosines >= best - _SAME_ANGLE)
        nearest = on_line[int(np.argmin(lengths[on_line]))]
        return self._names[int(nearest)]

