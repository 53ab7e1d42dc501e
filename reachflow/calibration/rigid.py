"""Rigid transforms: poses as rotation + translation, their roll-pitch-yaw form, and the
least-squares fit of one point set onto another (Kabsch).

Poses are written in a workcell as a position in metres and roll, pitch, yaw in degrees
with R = Rz(yaw)·Ry(pitch)·Rx(roll) (the ``frame:`` key's order, and PyBullet's); the
arithmetic is done on matrices, because composing and inverting angles directly is
where sign mistakes hide.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from reachflow.perception.projection import rotation_from_rpy_deg

Vector = tuple[float, float, float]


@dataclass(frozen=True)
class RigidTransform:
    """``p' = rotation · p + translation``: the pose of frame B in frame A maps B's
    coordinates to A's."""

    rotation: np.ndarray
    translation: np.ndarray

    @classmethod
    def identity(cls) -> RigidTransform:
        return cls(np.eye(3), np.zeros(3))

    @classmethod
    def from_position_rpy(
        cls, position: Sequence[float], rpy_deg: Sequence[float]
    ) -> RigidTransform:
        """From a workcell pose key (``sensor_position`` + ``sensor_rpy_deg``, ...)."""
        return cls(rotation_from_rpy_deg(rpy_deg), np.asarray(position, dtype=float))

    def apply(self, points: np.ndarray | Sequence[float]) -> np.ndarray:
        """Points (one, or N×3) mapped through the transform."""
        p = np.asarray(points, dtype=float)
        return p @ self.rotation.T + self.translation

    def inverse(self) -> RigidTransform:
        r = self.rotation.T
        return RigidTransform(r, -r @ self.translation)

    def __matmul__(self, other: RigidTransform) -> RigidTransform:
        """``self ∘ other``: first ``other``, then ``self``."""
        return RigidTransform(
            self.rotation @ other.rotation, self.rotation @ other.translation + self.translation
        )

    @property
    def position(self) -> Vector:
        x, y, z = (float(v) for v in self.translation)
        return (x, y, z)

    @property
    def rpy_deg(self) -> Vector:
        return rpy_deg_from_rotation(self.rotation)


def rpy_deg_from_rotation(rotation: np.ndarray) -> Vector:
    """Roll, pitch, yaw in degrees with R = Rz(yaw)·Ry(pitch)·Rx(roll); pitch in
    [-90, 90].

    At pitch ±90° (a sensor looking straight down) roll and yaw turn about the same
    axis; the roll is then 0 and the yaw carries the whole turn, which is the same
    rotation.
    """
    r = np.asarray(rotation, dtype=float)
    cos_pitch = math.hypot(r[0, 0], r[1, 0])
    pitch = math.atan2(-r[2, 0], cos_pitch)
    if cos_pitch > 1e-9:
        roll = math.atan2(r[2, 1], r[2, 2])
        yaw = math.atan2(r[1, 0], r[0, 0])
    else:
        roll = 0.0
        yaw = math.atan2(-r[0, 1], r[1, 1])
    return (math.degrees(roll), math.degrees(pitch), math.degrees(yaw))


def rotation_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The angle of the rotation that turns ``a`` into ``b``, degrees (0 to 180)."""
    relative = np.asarray(a, dtype=float).T @ np.asarray(b, dtype=float)
    cos = (float(np.trace(relative)) - 1.0) / 2.0
    return math.degrees(math.acos(min(1.0, max(-1.0, cos))))


def nearest_rotation(matrix: np.ndarray) -> np.ndarray:
    """The rotation closest to ``matrix`` (Frobenius norm); never a reflection."""
    u, _, vt = np.linalg.svd(np.asarray(matrix, dtype=float))
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    return u @ np.diag([1.0, 1.0, d]) @ vt


def mean_rotation(rotations: Sequence[np.ndarray]) -> np.ndarray:
    """The chordal mean: the rotation nearest the average of the matrices. For
    rotations a few degrees apart it is their mean to well below a hundredth of one."""
    return nearest_rotation(np.mean(np.asarray(rotations, dtype=float), axis=0))


def fit_rigid(source: np.ndarray, target: np.ndarray) -> RigidTransform:
    """The rotation and translation that best map ``source`` points onto ``target``
    points (N×3 each, N ≥ 3, not all on one line), least squares: Kabsch's method,
    which is Umeyama's without the scale (a robot and a sensor both measure metres).
    """
    src = np.asarray(source, dtype=float)
    dst = np.asarray(target, dtype=float)
    if src.shape != dst.shape or src.ndim != 2 or src.shape[1] != 3 or len(src) < 3:
        raise ValueError("fit_rigid needs two N×3 arrays of the same shape, N >= 3")
    src_mean, dst_mean = src.mean(axis=0), dst.mean(axis=0)
    covariance = (dst - dst_mean).T @ (src - src_mean)
    rotation = nearest_rotation(covariance)
    return RigidTransform(rotation, dst_mean - rotation @ src_mean)
