"""What a frame-producing sensor delivers and what a pose model finds in it.

One convention for every source (Kinect, RGB-D recordings, ROS bags, the simulator's
camera), chosen to be the Kinect v1's own so a live frame needs no conversion: colour
as RGB ``uint8`` (H, W, 3), depth registered to colour as ``uint16`` millimetres
(H, W), 0 wherever the sensor has no reading. A source with depth in metres (ROS
``32FC1``, NaN invalid) converts once, with :func:`depth_mm_from_metres`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachflow.perception.projection import PinholeIntrinsics


@dataclass(frozen=True, slots=True)
class Frame:
    """One RGB-D frame.

    ``t`` is seconds on the run's clock (for a recording, its own time). ``intrinsics``
    is what the sensor itself says about its optics (a ROS ``CameraInfo``), when it says
    anything; the localizer prefers the workcell's own numbers. ``seq`` counts frames
    as the sensor delivered them, so a consumer can tell how many it skipped.
    """

    t: float
    rgb: np.ndarray
    depth_mm: np.ndarray
    intrinsics: PinholeIntrinsics | None = None
    seq: int = 0

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return int(self.rgb.shape[1]), int(self.rgb.shape[0])


@dataclass(frozen=True, slots=True)
class Keypoint:
    """A body keypoint a pose model found: pixel of the original image, and confidence.

    ``u`` runs right along a row, ``v`` down a column, in pixels of the frame the model
    was given (not of the resized network input). ``confidence`` is in [0, 1].
    """

    u: float
    v: float
    confidence: float


def depth_mm_from_metres(depth_m: np.ndarray) -> np.ndarray:
    """Float metres (NaN, inf, ≤ 0 invalid) → uint16 millimetres with 0 invalid."""
    depth = np.asarray(depth_m, dtype=np.float64)
    valid = np.isfinite(depth) & (depth > 0.0) & (depth < 65.535)
    return np.where(valid, np.rint(np.where(valid, depth, 0.0) * 1000.0), 0).astype(np.uint16)
