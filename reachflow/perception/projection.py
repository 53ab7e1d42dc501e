"""Pixel + depth → 3-D point in the sensor frame: the thesis' FOV equations and a pinhole.

The sensor frame is the workcell ``frame:`` key's: x forward from the sensor, y left,
z up. Depth is z-depth (distance along the optical axis), which is what a Kinect v1
reports and what :class:`reachflow_pybullet.camera.KinectCamera` renders.

The simulator's camera renders with these intrinsics and the localizer inverts them, so
both sides of the perception tests share one definition.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

KINECT_FOV_DEG = (57.0, 43.0)
"""Kinect v1 fields of view (horizontal, vertical), from the thesis."""
KINECT_SIZE = (640, 480)


@dataclass(frozen=True)
class PinholeIntrinsics:
    """Focal lengths and principal point in pixels; pixel (0, 0)'s centre is at (0, 0)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int = 640
    height: int = 480

    @classmethod
    def from_vertical_fov(cls, width: int, height: int, fov_v_deg: float) -> PinholeIntrinsics:
        """Square pixels and a centred principal point, as an OpenGL FOV projection has."""
        f = (height / 2.0) / math.tan(math.radians(fov_v_deg) / 2.0)
        return cls(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height)

    def fov_deg(self) -> tuple[float, float]:
        """The (horizontal, vertical) fields of view these intrinsics imply."""
        return (
            math.degrees(2.0 * math.atan(self.width / 2.0 / self.fx)),
            math.degrees(2.0 * math.atan(self.height / 2.0 / self.fy)),
        )


KINECT_V1 = PinholeIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
"""The registered Kinect v1 intrinsics issue 4 names (they imply about 62.7° × 49.1°)."""


def pixel_to_point(
    px: float,
    py: float,
    depth_m: float,
    method: str = "fov",
    *,
    size: Sequence[int] = KINECT_SIZE,
    fov_deg: Sequence[float] = KINECT_FOV_DEG,
    intrinsics: PinholeIntrinsics = KINECT_V1,
) -> np.ndarray | None:
    """The sensor-frame point [x, y, z] seen at pixel (px, py) with z-depth ``depth_m``.

    ``method="fov"`` is the thesis' equations (an angle linear in the pixel index, with
    ``size`` = W×H and ``fov_deg`` = θh, θv); ``"pinhole"`` uses ``intrinsics``. Invalid
    depth (zero, negative, NaN, infinite) gives ``None``: no point is better than a wrong
    one.
    """
    if not math.isfinite(depth_m) or depth_m <= 0.0:
        return None
    if method == "fov":
        width, height = size
        theta_h, theta_v = (math.radians(v) for v in fov_deg)
        phi_h = -theta_h / 2.0 + theta_h / width * px
        phi_v = -theta_v / 2.0 + theta_v / height * py
        return np.array([depth_m, depth_m * math.tan(-phi_h), depth_m * math.tan(-phi_v)])
    if method == "pinhole":
        k = intrinsics
        return np.array(
            [depth_m, -(px - k.cx) * depth_m / k.fx, -(py - k.cy) * depth_m / k.fy]
        )
    raise ValueError(f"unknown localisation method {method!r}: use 'fov' or 'pinhole'")


def point_to_pixel(
    point: Sequence[float], intrinsics: PinholeIntrinsics = KINECT_V1
) -> tuple[float, float] | None:
    """Where a sensor-frame point projects (pinhole); ``None`` behind the sensor."""
    x, y, z = (float(v) for v in point)
    if x <= 0.0:
        return None
    k = intrinsics
    return k.cx - k.fx * y / x, k.cy - k.fy * z / x


def rotation_from_rpy_deg(rpy_deg: Sequence[float]) -> np.ndarray:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll): the workcell ``frame:`` key's (and PyBullet's) order.

    A positive pitch tilts the sensor's x axis (forward) downwards.
    """
    roll, pitch, yaw = (math.radians(float(v)) for v in rpy_deg)
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll), math.sin(roll), math.cos(pitch),
        math.sin(pitch), math.cos(yaw), math.sin(yaw),
    )
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


@dataclass(frozen=True)
class SensorPose:
    """The sensor's pose in the workcell frame: the workcell ``frame:`` key.

    Without a ``frame:`` key the sensor frame is the workcell frame (DESIGN.md).
    """

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def from_frame_key(cls, frame: dict | None) -> SensorPose:
        """From the validated workcell's ``frame`` (defaults already filled), or None."""
        if not frame:
            return cls()
        return cls(
            tuple(float(v) for v in frame["sensor_position"]),  # type: ignore[arg-type]
            tuple(float(v) for v in frame["sensor_rpy_deg"]),  # type: ignore[arg-type]
        )

    @property
    def rotation(self) -> np.ndarray:
        return rotation_from_rpy_deg(self.rpy_deg)

    def to_workcell(self, point: Sequence[float]) -> np.ndarray:
        """A sensor-frame point in the workcell frame."""
        return self.rotation @ np.asarray(point, dtype=float) + np.asarray(self.position)

    def to_sensor(self, point: Sequence[float]) -> np.ndarray:
        """A workcell-frame point in the sensor frame."""
        return self.rotation.T @ (np.asarray(point, dtype=float) - np.asarray(self.position))
