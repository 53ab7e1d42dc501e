"""A simulated Kinect v1 in a PyBullet scene: colour and registered z-depth frames.

So the perception pipeline (pose model → localizer, issue 4) can be tested end to end
on synthetic frames whose geometry is known exactly. Rendering uses ``ER_TINY_RENDERER``
(software, headless, works in ``p.DIRECT``). Depth follows the Kinect's conventions:
millimetres as uint16, distance along the optical axis (not along the ray), registered
to colour (trivially: one virtual camera renders both), and 0 wherever the sensor would
have no reading — background, nearer than ``min_range_m`` or farther than
``max_range_m``. A pixel either has its true depth or 0, never a wrong depth.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from reachflow.api import KINECT_FOV_DEG, Frame, PinholeIntrinsics, SensorPose

DEFAULT_MAX_RANGE_M = 4.0
DEFAULT_MIN_RANGE_M = 0.4
"""A Kinect v1 reads nothing nearer than about 0.4–0.8 m; 0.4 m is its near mode."""
_NEAR_CLIP_M = 0.05
_FAR_MARGIN_M = 0.5
"""The far clip plane sits this much beyond ``max_range_m`` (depth precision is fine)."""


def opengl_projection(
    intrinsics: PinholeIntrinsics, near_m: float, far_m: float
) -> list[float]:
    """The column-major OpenGL projection that renders exactly these intrinsics.

    For a centred principal point and fx = fy this equals PyBullet's
    ``computeProjectionMatrixFOV(fov_v, W/H, near, far)``; an off-centre principal point
    or fx ≠ fy (a real calibration) is possible too.
    """
    k, w, h = intrinsics, intrinsics.width, intrinsics.height
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 * k.fx / w
    m[0, 2] = 1.0 - (2.0 * k.cx + 1.0) / w
    m[1, 1] = 2.0 * k.fy / h
    m[1, 2] = (2.0 * k.cy + 1.0) / h - 1.0
    m[2, 2] = -(far_m + near_m) / (far_m - near_m)
    m[2, 3] = -2.0 * far_m * near_m / (far_m - near_m)
    m[3, 2] = -1.0
    return [float(v) for v in m.flatten(order="F")]


def tiny_renderer_intrinsics(intrinsics: PinholeIntrinsics) -> PinholeIntrinsics:
    """The intrinsics to hand ``ER_TINY_RENDERER`` so that its image has ``intrinsics``.

    The tiny renderer samples each pixel at its corner, not at its centre as OpenGL
    does, so an exact OpenGL projection comes out half a pixel off: objects half a pixel
    right and half a pixel up (measured: sphere centroids off by +0.5 px in u and -0.5
    px in v). Half a pixel is 1.5 mm at 1.5 m; calibrating against such a camera
    (``reachflow teach base``) would learn the renderer's offset as a pose error.
    """
    k = intrinsics
    return PinholeIntrinsics(k.fx, k.fy, k.cx - 0.5, k.cy + 0.5, k.width, k.height)


class KinectCamera:
    """A Kinect v1 at a fixed pose in a PyBullet client's scene (plain class, not a component).

    ``client`` is the physics client id of the scene to render (the ``pybullet`` robot's).
    The pose is the workcell ``frame:`` key's: ``sensor_position`` in metres and
    ``sensor_rpy_deg``, x forward from the sensor, y left, z up. Without ``intrinsics``
    the projection is built from the vertical field of view and the aspect ratio (square
    pixels), so with the default 43° the horizontal field is 55.4°, not the nominal 57°;
    pass ``intrinsics`` (e.g. ``reachflow.perception.projection.KINECT_V1``) to render a
    calibrated camera.
    """

    def __init__(
        self,
        client: int,
        sensor_position: Sequence[float] = (0.0, 0.0, 0.0),
        sensor_rpy_deg: Sequence[float] = (0.0, 0.0, 0.0),
        width: int = 640,
        height: int = 480,
        fov_deg: Sequence[float] = KINECT_FOV_DEG,
        *,
        intrinsics: PinholeIntrinsics | None = None,
        min_range_m: float = DEFAULT_MIN_RANGE_M,
        max_range_m: float = DEFAULT_MAX_RANGE_M,
    ) -> None:
        if intrinsics is None:
            intrinsics = PinholeIntrinsics.from_vertical_fov(width, height, float(fov_deg[1]))
        elif (intrinsics.width, intrinsics.height) != (width, height):
            raise ValueError(
                f"intrinsics are for {intrinsics.width}×{intrinsics.height}, "
                f"the camera renders {width}×{height}"
            )
        if not 0.0 <= min_range_m < max_range_m:
            raise ValueError("need 0 <= min_range_m < max_range_m")
        self.client = int(client)
        self.pose = SensorPose(
            tuple(float(v) for v in sensor_position),  # type: ignore[arg-type]
            tuple(float(v) for v in sensor_rpy_deg),  # type: ignore[arg-type]
        )
        self.position = np.asarray(self.pose.position)
        self.rotation = self.pose.rotation
        self.width, self.height = int(width), int(height)
        self.fov_deg = (float(fov_deg[0]), float(fov_deg[1]))
        self.intrinsics = intrinsics
        self.min_range_m, self.max_range_m = float(min_range_m), float(max_range_m)
        self._near, self._far = _NEAR_CLIP_M, self.max_range_m + _FAR_MARGIN_M
        self._view = self._view_matrix()
        self._projection = opengl_projection(
            tiny_renderer_intrinsics(intrinsics), self._near, self._far
        )

    def sensor_to_workcell(self, point: Sequence[float]) -> np.ndarray:
        """A sensor-frame point in the workcell frame."""
        return self.pose.to_workcell(point)

    def workcell_to_sensor(self, point: Sequence[float]) -> np.ndarray:
        """A workcell-frame point in the sensor frame."""
        return self.pose.to_sensor(point)

    def capture(self, t: float = 0.0) -> Frame:
        """Render the scene now; ``t`` is stamped on the frame as given."""
        import pybullet as p

        _, _, rgba, depth_buffer, segmentation = p.getCameraImage(
            self.width,
            self.height,
            viewMatrix=self._view,
            projectionMatrix=self._projection,
            renderer=p.ER_TINY_RENDERER,
            shadow=0,
            physicsClientId=self.client,
        )
        shape = (self.height, self.width)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(*shape, 4)[:, :, :3].copy()
        depth_m = self._metric_depth(np.asarray(depth_buffer, dtype=np.float64).reshape(shape))
        hit = np.asarray(segmentation).reshape(shape) >= 0
        valid = hit & (depth_m >= self.min_range_m) & (depth_m <= self.max_range_m)
        depth_mm = np.where(valid, np.rint(depth_m * 1000.0), 0.0).astype(np.uint16)
        return Frame(float(t), rgb, depth_mm, self.intrinsics)

    def _metric_depth(self, buffer: np.ndarray) -> np.ndarray:
        """OpenGL's nonlinear depth buffer (0 at near, 1 at far) → z-depth in metres."""
        near, far = self._near, self._far
        return far * near / (far - (far - near) * buffer)

    def _view_matrix(self) -> list[float]:
        """Column-major world→camera matrix; OpenGL's camera looks along −Z with Y up.

        Camera axes in the workcell frame: X = −y_sensor (right), Y = z_sensor (up),
        Z = −x_sensor (behind).
        """
        axes = np.column_stack(
            [-self.rotation[:, 1], self.rotation[:, 2], -self.rotation[:, 0]]
        )
        view = np.eye(4)
        view[:3, :3] = axes.T
        view[:3, 3] = -axes.T @ self.position
        return [float(v) for v in view.flatten(order="F")]

    def describe(self) -> dict[str, Any]:
        """The camera's settings, for logs and benchmark reports."""
        k = self.intrinsics
        return {
            "size": [self.width, self.height],
            "intrinsics": {"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy},
            "rendered_fov_deg": [round(v, 2) for v in k.fov_deg()],
            "range_m": [self.min_range_m, self.max_range_m],
        }
