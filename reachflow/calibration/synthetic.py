"""Synthetic camera images of printed ArUco markers at known poses.

For testing ``teach frame`` without a camera, and for trying it: a marker bitmap (with
its white quiet zone) is warped by the exact homography a pinhole camera at a known pose
would see, rendered at ``supersample`` times the resolution and averaged down (so edges
fall where the geometry puts them, to a fraction of a pixel, as a lens's blur would),
then blurred and given sensor noise. The truth is the pose the caller gave, so a
recovered pose can be checked against it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from reachflow.calibration.aruco import SENSOR_FROM_OPENCV, camera_matrix, marker_dictionary
from reachflow.calibration.rigid import RigidTransform
from reachflow.perception.projection import PinholeIntrinsics

QUIET_MODULES = 1
"""White border around the black square, in marker modules: what the printed marker has."""


@dataclass(frozen=True)
class PlacedMarker:
    """A printed marker: its id, the side of its black square and its pose in the
    workcell frame (its frame as :mod:`reachflow.calibration.aruco` defines it)."""

    id: int
    size_m: float
    pose: RigidTransform


def marker_bitmap(dictionary: str, marker_id: int, module_px: int) -> np.ndarray:
    """The marker with its quiet zone, grey ``uint8``, ``module_px`` pixels per module."""
    import cv2

    d = marker_dictionary(dictionary)
    modules = int(d.markerSize) + 2
    square = cv2.aruco.generateImageMarker(d, marker_id, modules * module_px, borderBits=1)
    pad = QUIET_MODULES * module_px
    return np.pad(square, pad, constant_values=255)


def render_markers(
    sensor: RigidTransform,
    intrinsics: PinholeIntrinsics,
    markers: Sequence[PlacedMarker],
    dictionary: str,
    rng: np.random.Generator,
    *,
    noise_grey: float = 2.0,
    blur_px: float = 0.7,
    supersample: int = 4,
) -> np.ndarray:
    """An RGB image (H×W×3 ``uint8``) of ``markers`` seen by a camera at ``sensor``
    (the sensor's pose in the workcell frame, reachflow's axes: x forward, y left, z up)
    on a textured grey background, with Gaussian blur and noise."""
    import cv2

    k, s = intrinsics, supersample
    width, height = k.width * s, k.height * s
    # A table top: grey with some slow variation, never flat (thresholds must cope).
    coarse = rng.uniform(90.0, 170.0, size=(k.height // 40 + 2, k.width // 40 + 2))
    canvas = cv2.resize(coarse, (width, height), interpolation=cv2.INTER_CUBIC)
    # Pixel centres stay at integers at either resolution: x_hi = s·x + (s - 1)/2.
    hi = np.array([[s, 0.0, (s - 1) / 2.0], [0.0, s, (s - 1) / 2.0], [0.0, 0.0, 1.0]])
    to_camera = sensor.inverse()
    for marker in markers:
        bitmap = marker_bitmap(dictionary, marker.id, module_px=40).astype(np.float64)
        in_sensor = to_camera @ marker.pose
        rotation = SENSOR_FROM_OPENCV.T @ in_sensor.rotation
        translation = SENSOR_FROM_OPENCV.T @ in_sensor.translation
        plane_to_pixels = camera_matrix(k) @ np.column_stack(
            [rotation[:, 0], rotation[:, 1], translation]
        )
        modules = bitmap.shape[0] / 40
        side_m = marker.size_m * modules / (modules - 2 * QUIET_MODULES)
        m = side_m / bitmap.shape[0]
        # Bitmap pixel centre (col, row) -> marker plane (x right, y up), metres.
        bitmap_to_plane = np.array(
            [[m, 0.0, -side_m / 2 + m / 2], [0.0, -m, side_m / 2 - m / 2], [0.0, 0.0, 1.0]]
        )
        homography = hi @ plane_to_pixels @ bitmap_to_plane
        cv2.warpPerspective(
            bitmap, homography, (width, height), dst=canvas,
            flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_TRANSPARENT,
        )
    image = cv2.resize(canvas, (k.width, k.height), interpolation=cv2.INTER_AREA)
    if blur_px > 0:
        image = cv2.GaussianBlur(image, (0, 0), blur_px)
    image = image + rng.normal(0.0, noise_grey, size=image.shape)
    grey = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    return np.repeat(grey[:, :, None], 3, axis=2)


def looking_at(
    eye: Sequence[float], target: Sequence[float], roll_deg: float = 0.0
) -> RigidTransform:
    """A sensor pose at ``eye`` whose optical axis (x) points at ``target``, with its
    y axis level (then turned by ``roll_deg`` about the optical axis): how one aims a
    camera. Workcell z is up."""
    forward = np.asarray(target, dtype=float) - np.asarray(eye, dtype=float)
    forward /= np.linalg.norm(forward)
    left = np.cross([0.0, 0.0, 1.0], forward)
    if np.linalg.norm(left) < 1e-9:  # looking straight up or down
        left = np.array([0.0, 1.0, 0.0])
    left /= np.linalg.norm(left)
    up = np.cross(forward, left)
    rotation = np.column_stack([forward, left, up])
    c, s_ = np.cos(np.radians(roll_deg)), np.sin(np.radians(roll_deg))
    roll = np.array([[1.0, 0.0, 0.0], [0.0, c, -s_], [0.0, s_, c]])
    return RigidTransform(rotation @ roll, np.asarray(eye, dtype=float))
