"""Where a real UR's arm is, from what it streams: the ``RobotGeometry`` service.

The controller streams ``actual_q`` and ``actual_qd`` every cycle; the model named by
``arm:`` (Universal Robots' published DH table, :data:`reachflow.api.UR_MODELS`) turns
them into the capsule surface the conflict judge, ``critical_map: auto`` and the
distance guard measure the hand against, exactly as they do for the PyBullet arm.

A wrong ``arm:`` would put that surface somewhere the arm is not, so the model is checked
against the controller while the arm works: the controller's own kinematics report the
TCP, which sits a fixed tool offset from the flange. Seen from the model's flange, that
offset must stay the same at every pose; with the wrong model it wanders as the arm
moves (:class:`ArmModelCheck`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from reachflow.api import UR_MODELS, Capsule, URArm

LARGEST_TOOL_OFFSET_M = 0.35
"""A TCP further from the flange than this is taken as a sign of the wrong model: grippers
and screwdrivers on a UR sit within about 0.3 m of the flange."""


class UrArmGeometry:
    """The arm's joints as last streamed, and its surface, for one ``arm:`` model."""

    def __init__(
        self,
        model: str,
        base_position: Sequence[float],
        base_rpy_deg: Sequence[float],
        stop_deceleration_rad_s2: float,
    ) -> None:
        self.model = model
        self._arm = URArm(base_position, base_rpy_deg, UR_MODELS[model])
        self._at_origin = URArm(dims=UR_MODELS[model])
        self._deceleration = stop_deceleration_rad_s2
        self._q = np.zeros(6)
        self._qd = np.zeros(6)

    def observe(self, q: Sequence[float], qd: Sequence[float]) -> None:
        """The latest streamed joint values (radians) and velocities (rad/s)."""
        self._q = np.asarray(q, dtype=float)
        self._qd = np.asarray(qd, dtype=float)

    def joints(self) -> np.ndarray:
        return self._q.copy()

    def joint_velocities(self) -> np.ndarray:
        return self._qd.copy()

    def stop_joints(self) -> np.ndarray:
        """Where a pause now leaves the joints: the controller brings them to rest along
        the path, the leading axis at the stop deceleration, so every joint covers
        ``qd · t / 2`` in the leading axis' braking time ``t``."""
        leading = float(np.max(np.abs(self._qd))) if self._qd.size else 0.0
        if leading <= 0.0:
            return self._q.copy()
        braking_s = leading / self._deceleration
        return self._q + self._qd * braking_s / 2.0

    def arm_capsules(self) -> list[Capsule]:
        return self._arm.capsules(self._q)

    def surface_model(self) -> URArm:
        return self._arm

    def flange(self, q: Sequence[float]) -> np.ndarray:
        """The model's flange frame at ``q`` in the robot's base frame (as the controller
        reports its TCP)."""
        return self._at_origin.flange(q)


class ArmModelCheck:
    """Whether ``arm:`` is the arm that streams these joints and TCP positions.

    It compares the tool offset the model implies (the reported TCP in the model's flange
    frame) at poses at least ``MOVED_RAD`` apart. The right model gives the same offset
    at each, to the controller's rounding; a wrong one is off by centimetres within a
    few moves. A first offset longer than any tool is reported at once.
    """

    MOVED_RAD = 0.3
    """How far (largest joint change) the arm moves between two comparisons."""
    DRIFT_M = 0.02
    """How much the implied tool offset may change before the model is called wrong."""

    def __init__(self, arm: UrArmGeometry) -> None:
        self._arm = arm
        self._first: np.ndarray | None = None
        self._last_q: np.ndarray | None = None
        self.reported = False

    def due(self, q: Sequence[float]) -> bool:
        """Whether ``q`` is far enough from the last compared pose to compare again."""
        if self.reported:
            return False
        return self._last_q is None or float(
            np.max(np.abs(np.asarray(q, dtype=float) - self._last_q))
        ) >= self.MOVED_RAD

    def observe(self, q: Sequence[float], tcp: Sequence[float]) -> str | None:
        """Compare the pose ``q`` with its reported TCP; the problem, once, or None."""
        frame = self._arm.flange(q)
        offset = frame[:3, :3].T @ (np.asarray(tcp, dtype=float) - frame[:3, 3])
        self._last_q = np.asarray(q, dtype=float)
        if self._first is None:
            self._first = offset
            length = float(np.linalg.norm(offset))
            if length <= LARGEST_TOOL_OFFSET_M:
                return None
            return self._report(f"puts the flange {length:.2f} m from the TCP the controller "
                                f"reports, more than a tool offset ({LARGEST_TOOL_OFFSET_M} m)",
                                q, tcp)
        drift = float(np.linalg.norm(offset - self._first))
        if drift <= self.DRIFT_M:
            return None
        return self._report(f"implies a tool offset that changed by {drift * 1000:.0f} mm as "
                            "the arm moved, which a real tool never does", q, tcp)

    def _report(self, what: str, q: Sequence[float], tcp: Sequence[float]) -> str:
        self.reported = True
        reported = np.asarray(tcp, dtype=float)
        best = min(
            UR_MODELS,
            key=lambda name: float(np.linalg.norm(
                reported - URArm(dims=UR_MODELS[name]).flange(q)[:3, 3]
            )),
        )
        hint = f"; these joints fit `arm: {best}` best" if best != self._arm.model else ""
        return (f"`arm: {self._arm.model}` {what}: the arm's surface for the conflict check "
                f"and the distance guard would be wrong{hint}. Set `arm:` to the robot's "
                "model")
