"""The UR10 as geometry: Denavit–Hartenberg forward kinematics and a capsule surface.

Why in the core, in numpy: the conflict check (:mod:`reachflow.sweep`) and
``critical_map: auto`` need the arm's surface at joint values it has not reached yet,
for any backend that knows it drives a UR10: the PyBullet simulation (whose URDF is
written from this very table, so it measures contacts against exactly this surface) and
a real UR over RTDE. One table, shared, instead of a copy per plugin.

Frames follow the standard DH convention of Universal Robots' published table: joint
*i* turns about ``z`` of frame *i−1*; link *i*'s frame is frame *i−1* turned by ``θi``,
and the next joint sits at ``(a_i, 0, d_i)`` in it, turned by ``α_i`` about ``x``; the
flange (``tool0``) is DH frame 6.

The DH chain puts the upper arm and forearm in the plane of the base axis; the real arm
has them offset sideways along the shoulder-lift axis (``SHOULDER_OFFSET_M`` for the
upper arm, ``SHOULDER_OFFSET_M + ELBOW_OFFSET_M`` for the forearm, from Universal
Robots' ``ur_description``). Those offsets move only the capsules, never a joint, so the
model stays the DH model while its surface is where the real arm's is (within the
capsule radii, round approximations of the UR10's housings and tubes).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

UR10_D_M = (0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922)
UR10_A_M = (0.0, -0.612, -0.5723, 0.0, 0.0, 0.0)
UR10_ALPHA_RAD = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
"""Universal Robots' published DH parameters of the UR10 (CB3 and e-Series share them)."""

SHOULDER_OFFSET_M = 0.220941
ELBOW_OFFSET_M = -0.1719
"""Sideways offsets of the upper arm and forearm along the shoulder-lift axis."""

LINK_NAMES = (
    "base_link",
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)
"""The names of ``ur_description``, so a ``contact`` event's ``link`` reads the same."""
FLANGE_LINK = "tool0"


@dataclass(frozen=True)
class LinkCapsule:
    """A capsule between two points of a link's own frame (metres)."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float


def link_capsules() -> dict[str, tuple[LinkCapsule, ...]]:
    """The arm's surface, link by link, each capsule in its link's own frame."""
    d1, _, _, d4, d5, d6 = UR10_D_M
    a2, a3 = UR10_A_M[1], UR10_A_M[2]
    upper = SHOULDER_OFFSET_M
    fore = SHOULDER_OFFSET_M + ELBOW_OFFSET_M
    return {
        "shoulder_link": (LinkCapsule((0, 0, 0), (0, 0, d1), 0.075),),
        "upper_arm_link": (
            LinkCapsule((0, 0, 0), (0, 0, upper), 0.075),  # shoulder-lift housing
            LinkCapsule((0, 0, upper), (a2, 0, upper), 0.06),  # upper-arm tube
        ),
        "forearm_link": (
            LinkCapsule((0, 0, fore), (0, 0, upper), 0.06),  # elbow housing
            LinkCapsule((0, 0, fore), (a3, 0, fore), 0.05),  # forearm tube
        ),
        "wrist_1_link": (LinkCapsule((0, 0, fore), (0, 0, d4), 0.045),),
        "wrist_2_link": (LinkCapsule((0, 0, 0), (0, 0, d5), 0.045),),
        "wrist_3_link": (LinkCapsule((0, 0, 0), (0, 0, d6), 0.045),),
    }


def rotation_from_rpy_deg(rpy_deg: Sequence[float]) -> np.ndarray:
    """Roll, pitch, yaw about the fixed x, y, z axes (as URDF and PyBullet turn them)."""
    roll, pitch, yaw = (math.radians(float(v)) for v in rpy_deg)
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
        math.cos(yaw), math.sin(yaw),
    )
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


class UR10Arm:
    """The UR10 placed in the workcell: link frames and capsules at any joint values.

    Vectorised over poses, because a swept volume asks for dozens of poses at once.
    """

    def __init__(
        self,
        base_position: Sequence[float] = (0.0, 0.0, 0.0),
        base_rpy_deg: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        self._base = np.eye(4)
        self._base[:3, :3] = rotation_from_rpy_deg(base_rpy_deg)
        self._base[:3, 3] = np.asarray(base_position, dtype=float)
        pieces = link_capsules()
        order = {name: i for i, name in enumerate(LINK_NAMES)}
        self._capsule_link = np.array(
            [order[link] for link, caps in pieces.items() for _ in caps], dtype=int
        )
        self._capsule_start = np.array([c.start for caps in pieces.values() for c in caps])
        self._capsule_end = np.array([c.end for caps in pieces.values() for c in caps])
        self.capsule_radius = np.array([c.radius for caps in pieces.values() for c in caps])
        """Radius of each capsule, in the order :meth:`capsule_points` gives them."""

    def link_frames(self, joints: np.ndarray) -> np.ndarray:
        """``(N, 8, 4, 4)``: base link, the six links, then ``tool0``, per pose.

        ``joints`` is ``(6,)`` or ``(N, 6)`` radians.
        """
        q = np.atleast_2d(np.asarray(joints, dtype=float))
        n = q.shape[0]
        frames = np.empty((n, len(LINK_NAMES) + 1, 4, 4))
        current = np.broadcast_to(self._base, (n, 4, 4)).copy()
        frames[:, 0] = current
        for i in range(6):
            cos, sin = np.cos(q[:, i]), np.sin(q[:, i])
            turn = np.zeros((n, 4, 4))
            turn[:, 0, 0], turn[:, 0, 1] = cos, -sin
            turn[:, 1, 0], turn[:, 1, 1] = sin, cos
            turn[:, 2, 2] = turn[:, 3, 3] = 1.0
            link = current @ turn
            frames[:, i + 1] = link
            current = link @ _joint_offset(i)
        frames[:, -1] = current
        return frames

    def capsule_points(self, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(start, end)`` of every capsule, each ``(N, K, 3)`` in the workcell frame."""
        frames = self.link_frames(joints)[:, self._capsule_link]  # (N, K, 4, 4)
        rotation, origin = frames[..., :3, :3], frames[..., :3, 3]
        start = origin + np.einsum("nkij,kj->nki", rotation, self._capsule_start)
        end = origin + np.einsum("nkij,kj->nki", rotation, self._capsule_end)
        return start, end

    def capsules(self, joints: Sequence[float]) -> list[tuple[tuple[float, ...], ...]]:
        """The surface at one pose as ``(start, end, radius)`` tuples (the
        :class:`reachflow.services.RobotGeometry` form)."""
        start, end = self.capsule_points(np.asarray(joints, dtype=float))
        return [
            (tuple(map(float, s)), tuple(map(float, e)), float(r))
            for s, e, r in zip(start[0], end[0], self.capsule_radius, strict=True)
        ]

    def flange(self, joints: Sequence[float]) -> np.ndarray:
        """The flange frame (4×4, workcell frame) at one pose."""
        return self.link_frames(np.asarray(joints, dtype=float))[0, -1]


def _joint_offset(i: int) -> np.ndarray:
    """From link *i+1*'s frame to frame *i+1*: ``Trans(a, 0, d) · Rx(α)``."""
    cos, sin = math.cos(UR10_ALPHA_RAD[i]), math.sin(UR10_ALPHA_RAD[i])
    return np.array([
        [1.0, 0.0, 0.0, UR10_A_M[i]],
        [0.0, cos, -sin, 0.0],
        [0.0, sin, cos, UR10_D_M[i]],
        [0.0, 0.0, 0.0, 1.0],
    ])
