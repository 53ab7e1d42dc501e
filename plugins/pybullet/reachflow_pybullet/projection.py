"""Pixel + depth → 3-D point in the sensor frame: the thesis' FOV equations and a pinhole.

The sensor frame is the workcell ``frame:`` key's: x forward from the sensor, y left,
z up. Depth is z-depth (distance along the optical axis), which is what a Kinect v1
reports and what :class:`reachflow_pybullet.camera.KinectCamera` renders.

This module has no PyBullet dependency on purpose: issue 4's localizer can move it to
the core unchanged.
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
