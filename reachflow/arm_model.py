"""A UR arm as geometry: Denavit–Hartenberg forward kinematics and a capsule surface.

Why in the core, in numpy: the conflict check (:mod:`reachflow.sweep`) and
``critical_map: auto`` need the arm's surface at joint values it has not reached yet,
for any backend that knows which UR it drives: the PyBullet simulation (a UR10, whose
URDF is written from this very table, so it measures contacts against exactly this
surface) and a real UR over RTDE (its ``arm:`` option names the model). One table,
shared, instead of a copy per plugin.

Frames follow the standard DH convention of Universal Robots' published table: joint
*i* turns about ``z`` of frame *i−1*; link *i*'s frame is frame *i−1* turned by ``θi``,
and the next joint sits at ``(a_i, 0, d_i)`` in it, turned by ``α_i`` about ``x``; the
flange (``tool0``) is DH frame 6.

The DH chain puts the upper arm and forearm in the plane of the base axis; the real arm
has them offset sideways along the shoulder-lift axis (:class:`URDimensions`, from
Universal Robots' ``ur_description``). Those offsets move only the capsules, never a joint, so the
model stays the DH model while its surface is where the real arm's is (within the
capsule radii, round approximations of each model's housings and tubes).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

UR_ALPHA_RAD = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
"""The DH twists, the same on every Universal Robots six-axis arm."""


@dataclass(frozen=True)
class URDimensions:
    """One UR model's geometry: its published DH lengths, the sideways offsets of the
    upper arm and forearm along the shoulder-lift axis (``ur_description``), and how
    thick its links are."""

    d_m: tuple[float, float, float, float, float, float]
    a_m: tuple[float, float, float, float, float, float]
    shoulder_offset_m: float
    """The upper arm's sideways offset."""
    elbow_offset_m: float
    """The forearm's further offset from the upper arm (negative: back towards the base)."""
    radius_scale: float = 1.0
    """The capsule radii against the UR10's: round, generous approximations of the
    model's housings and tubes."""


def _ur(
    d1: float, d4: float, d5: float, d6: float, a2: float, a3: float,
    shoulder: float, elbow: float, radius_scale: float,
) -> URDimensions:
    """A UR's dimensions from the six numbers of its DH table that are not zero."""
    return URDimensions(
        (d1, 0.0, 0.0, d4, d5, d6), (0.0, a2, a3, 0.0, 0.0, 0.0), shoulder, elbow, radius_scale
    )


UR_MODELS: dict[str, URDimensions] = {
    #          d1        d4        d5       d6       a2        a3     shoulder  elbow  radii
    "ur3": _ur(0.1519, 0.11235, 0.08535, 0.0819, -0.24365, -0.21325, 0.1198, -0.0925, 0.7),
    "ur5": _ur(0.089159, 0.10915, 0.09465, 0.0823, -0.425, -0.39225, 0.13585, -0.1197, 0.85),
    "ur10": _ur(0.1273, 0.163941, 0.1157, 0.0922, -0.612, -0.5723, 0.220941, -0.1719, 1.0),
    "ur3e": _ur(0.15185, 0.13105, 0.08535, 0.0921, -0.24355, -0.2132, 0.120, -0.093, 0.7),
    "ur5e": _ur(0.1625, 0.1333, 0.0997, 0.0996, -0.425, -0.3922, 0.138, -0.131, 0.85),
    "ur10e": _ur(0.1807, 0.17415, 0.11985, 0.11655, -0.6127, -0.57155, 0.176, -0.137, 1.0),
    "ur16e": _ur(0.1807, 0.17415, 0.11985, 0.11655, -0.4784, -0.36, 0.176, -0.137, 1.0),
}
"""Universal Robots' published DH parameters, model by model (CB3 and e-Series differ),
with ``ur_description``'s link offsets. The UR20 and UR30 are left out: their link
offsets are not published in the same form, and a guessed surface is worse than none."""

UR10 = UR_MODELS["ur10"]
"""The thesis' arm, and the PyBullet simulation's."""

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


def link_capsules(dims: URDimensions = UR10) -> dict[str, tuple[LinkCapsule, ...]]:
    """The arm's surface, link by link, each capsule in its link's own frame."""
    d1, _, _, d4, d5, d6 = dims.d_m
    a2, a3 = dims.a_m[1], dims.a_m[2]
    upper = dims.shoulder_offset_m
    fore = dims.shoulder_offset_m + dims.elbow_offset_m
    k = dims.radius_scale
    return {
        "shoulder_link": (LinkCapsule((0, 0, 0), (0, 0, d1), 0.075 * k),),
        "upper_arm_link": (
            LinkCapsule((0, 0, 0), (0, 0, upper), 0.075 * k),  # shoulder-lift housing
            LinkCapsule((0, 0, upper), (a2, 0, upper), 0.06 * k),  # upper-arm tube
        ),
        "forearm_link": (
            LinkCapsule((0, 0, fore), (0, 0, upper), 0.06 * k),  # elbow housing
            LinkCapsule((0, 0, fore), (a3, 0, fore), 0.05 * k),  # forearm tube
        ),
        "wrist_1_link": (LinkCapsule((0, 0, fore), (0, 0, d4), 0.045 * k),),
        "wrist_2_link": (LinkCapsule((0, 0, 0), (0, 0, d5), 0.045 * k),),
        "wrist_3_link": (LinkCapsule((0, 0, 0), (0, 0, d6), 0.045 * k),),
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


class URArm:
    """A UR placed in the workcell: link frames and capsules at any joint values.

    Vectorised over poses, because a swept volume asks for dozens of poses at once.
    """

    def __init__(
        self,
        base_position: Sequence[float] = (0.0, 0.0, 0.0),
        base_rpy_deg: Sequence[float] = (0.0, 0.0, 0.0),
        dims: URDimensions = UR10,
    ) -> None:
        self.dims = dims
        self._offsets = [_joint_offset(dims, i) for i in range(6)]
        self._base = np.eye(4)
        self._base[:3, :3] = rotation_from_rpy_deg(base_rpy_deg)
        self._base[:3, 3] = np.asarray(base_position, dtype=float)
        pieces = link_capsules(dims)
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
            current = link @ self._offsets[i]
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


def _joint_offset(dims: URDimensions, i: int) -> np.ndarray:
    """From link *i+1*'s frame to frame *i+1*: ``Trans(a, 0, d) · Rx(α)``."""
    cos, sin = math.cos(UR_ALPHA_RAD[i]), math.sin(UR_ALPHA_RAD[i])
    return np.array([
        [1.0, 0.0, 0.0, dims.a_m[i]],
        [0.0, cos, -sin, 0.0],
        [0.0, sin, cos, dims.d_m[i]],
        [0.0, 0.0, 0.0, 1.0],
    ])
