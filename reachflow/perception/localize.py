"""Keypoint pixel + registered depth → hand position in the workcell frame, or why not.

A pose model gives one pixel; the depth image at that one pixel is the weakest link of
the whole chain (thesis 4.2: shadows and reflections read nothing, and a keypoint a few
pixels off the wrist reads the wall behind it). So the localizer:

1. reads a small window around the pixel, not the pixel alone, and takes the median of
   the readings that are non-zero and inside the sensor's range: holes and speckle are
   outvoted, and a window that is mostly hole or out of range gives no point at all;
2. refuses a depth that jumps away from the recent track faster than a hand can move
   (a keypoint that slipped onto the background reads farther, one on an occluding
   arm nearer); after a gap long enough for the hand to be anywhere, it accepts again;
3. projects the pixel with that depth (the thesis' FOV equations or a pinhole) and
   moves the point into the workcell frame with the workcell's ``frame:`` pose.

No point is better than a wrong one: a lost sample makes the tracker and the robot wait,
a wrong one can enter an area the hand never went near. Every refusal has a reason
(:data:`REASONS`) that the pipeline counts into the run's summary.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np

from reachflow.components import ComponentError
from reachflow.perception.projection import (
    KINECT_FOV_DEG,
    PinholeIntrinsics,
    SensorPose,
    pixel_to_point,
)
from reachflow.settings import Settings, SettingsError, option

if TYPE_CHECKING:
    from reachflow.perception.frames import Frame, Keypoint
    from reachflow.workcell.model import Workcell

OK = "ok"
OUTSIDE_IMAGE = "outside image"
"""The keypoint is not on the image (or is not a finite pixel)."""
NO_DEPTH = "no depth"
"""Too few pixels of the window have a reading at all (shadow, reflection, background)."""
OUT_OF_RANGE = "out of range"
"""The window has readings, but too few inside ``[min_depth_m, max_depth_m]``."""
DEPTH_JUMP = "depth jump"
"""The depth moved away from the recent track faster than a hand can."""
REASONS = (OK, OUTSIDE_IMAGE, NO_DEPTH, OUT_OF_RANGE, DEPTH_JUMP)

INTRINSIC_KEYS = ("fx", "fy", "cx", "cy")


@dataclass(frozen=True, slots=True)
class Located:
    """What the localizer made of one keypoint.

    ``point`` is ``(x, y, z)`` in metres in the workcell frame, or ``None``; ``reason``
    is :data:`OK` or why there is no point. ``depth_m`` is the window's median depth when
    one was measured (also for a refused jump), for diagnostics.
    """

    point: tuple[float, float, float] | None
    reason: str
    depth_m: float | None = None


class LocalizerOptions(Settings):
    """The workcell's ``localizer:`` key, with its defaults.

    Its schema is the core file's ``localizer`` section, which tests/test_core_settings.py
    keeps equal to this declaration; the comments under each field say why its default
    is what it is.
    """

    method: Literal["fov", "pinhole"] = option(
        "fov",
        description="Projection: `fov` (from the fields of view, thesis equations 4.1-4.8) "
        "or `pinhole` (camera intrinsics fx, fy, cx, cy).",
    )
    fov_deg: tuple[float, float] = option(
        KINECT_FOV_DEG,
        exclusive_minimum=0,
        exclusive_maximum=180,
        description="Horizontal and vertical field of view, in degrees. Default: the Kinect "
        "v1's [57, 43].",
    )
    # Pinhole focal lengths and principal point, in pixels of the frames the sensor
    # delivers. All four or none: without them ``pinhole`` uses the intrinsics the sensor
    # reports with each frame (a ROS ``CameraInfo``).
    fx: float | None = option(
        None,
        exclusive_minimum=0,
        description="Horizontal focal length, in pixels (pinhole). Give fx, fy, cx and cy "
        "together, or none of them: then the sensor's own intrinsics (a Kinect's, a bag's "
        "CameraInfo) are used.",
    )
    fy: float | None = option(
        None, exclusive_minimum=0, description="Vertical focal length, in pixels (pinhole)."
    )
    cx: float | None = option(
        None, description="Horizontal principal point, in pixels (pinhole)."
    )
    cy: float | None = option(None, description="Vertical principal point, in pixels (pinhole).")
    # 5 reads an 11×11 window. It is 2.1 cm wide at 1 m and 4.2 cm at 2 m (f = 525 px), so
    # it still fits inside a wrist (about 5 cm) at bench distances, and it is larger than
    # the Kinect v1's own correlation window (about 9×9 px), so one hole or speckle cannot
    # decide the depth.
    window_px: int = option(
        5,
        minimum=0,
        maximum=50,
        description="Half-width of the depth window around the keypoint, in pixels: the "
        "median of (2n+1)x(2n+1) readings is the keypoint's depth. Default 5 (11x11: about "
        "2 cm at 1 m, inside a wrist).",
    )
    # At least half, so the median is a reading of the surface that fills most of the
    # window rather than of an edge.
    min_valid_fraction: float = option(
        0.5,
        exclusive_minimum=0,
        maximum=1,
        description="Least share of the window that must read a depth in range; fewer gives "
        "no point. Default 0.5.",
    )
    # The Kinect v1 reads nothing reliable nearer than 0.4 m (its near mode; 0.8 m in
    # default mode).
    min_depth_m: float = option(
        0.4,
        minimum=0,
        description="Nearest depth trusted, in metres (a Kinect v1 reads nothing nearer than "
        "about 0.4 m). Default 0.4.",
    )
    # Beyond about 4.5 m a Kinect v1's depth error is several centimetres and growing with
    # the square of the distance.
    max_depth_m: float = option(
        4.5,
        exclusive_minimum=0,
        description="Farthest depth trusted, in metres. Default 4.5.",
    )
    # Always allowed: sensor noise, the keypoint moving between wrist and hand; the
    # allowance grows with time.
    max_depth_jump_m: float = option(
        0.10,
        minimum=0,
        description="Largest change of depth from the last accepted point, beyond what the "
        "hand can move meanwhile, in metres; a bigger jump (the keypoint slipped onto the "
        "background) gives no point. Default 0.10.",
    )
    # Reaches peak at about 1-2 m/s.
    max_hand_speed_m_s: float = option(
        2.5,
        minimum=0,
        description="Fastest the hand moves along the sensor's axis, in m/s: the allowed "
        "depth change grows by this per second since the last accepted point. Default 2.5.",
    )
    # By then the hand can be anywhere.
    track_reset_s: float = option(
        0.5,
        minimum=0,
        description="After this long without an accepted point (or when time goes "
        "backwards) the next point is accepted whatever its depth, in seconds. Default 0.5.",
    )

    schema_extra: ClassVar[Mapping[str, Any]] = {
        "dependentRequired": {
            key: [k for k in INTRINSIC_KEYS if k != key] for key in INTRINSIC_KEYS
        }
    }

    def problems(self) -> Iterator[str]:
        if not self.min_depth_m < self.max_depth_m:
            yield "min_depth_m: must be less than max_depth_m"

    @classmethod
    def from_workcell_key(cls, spec: Mapping[str, Any] | None) -> LocalizerOptions:
        """From the workcell's ``localizer`` dict (``None``: every default).

        :raises ComponentError: ``localizer.<key>: what is wrong`` for options given in
            code that the declaration refuses (a workcell file was checked already).
        """
        try:
            return cls.from_options(spec)
        except SettingsError as exc:
            raise ComponentError(exc.describe(("localizer",))) from None

    def intrinsics_for(self, width: int, height: int) -> PinholeIntrinsics | None:
        """The workcell's own pinhole intrinsics for frames of this size, if it gives them."""
        if self.fx is None or self.fy is None or self.cx is None or self.cy is None:
            return None
        return PinholeIntrinsics(self.fx, self.fy, self.cx, self.cy, width, height)


def scaled_intrinsics(k: PinholeIntrinsics, width: int, height: int) -> PinholeIntrinsics:
    """``k`` for an image resized to width × height (pixel centres at integers)."""
    if (k.width, k.height) == (width, height):
        return k
    sx, sy = width / k.width, height / k.height
    return PinholeIntrinsics(
        k.fx * sx, k.fy * sy, (k.cx + 0.5) * sx - 0.5, (k.cy + 0.5) * sy - 0.5, width, height
    )


def frame_intrinsics(options: LocalizerOptions, frame: Frame) -> PinholeIntrinsics | None:
    """The pinhole intrinsics of ``frame``: the workcell's own (``localizer: {fx, fy, cx,
    cy}``) when it gives them, else those the sensor reports with the frame, scaled to
    its size; None with neither. ``teach frame`` solves with the same ones."""
    width, height = frame.size
    own = options.intrinsics_for(width, height)
    if own is not None:
        return own
    if frame.intrinsics is not None:
        return scaled_intrinsics(frame.intrinsics, width, height)
    return None


class Localizer:
    """Keypoints of successive frames → points in the workcell frame (see the module).

    It keeps the depth and time of the last accepted point to refuse depth jumps, so use
    one localizer per sensor, fed in time order; :meth:`reset` forgets the track.
    """

    def __init__(
        self, options: LocalizerOptions | None = None, pose: SensorPose | None = None
    ) -> None:
        self.options = options or LocalizerOptions()
        self.pose = pose or SensorPose()
        self._rotation = self.pose.rotation
        self._position = np.asarray(self.pose.position, dtype=float)
        self._last: tuple[float, float] | None = None
        """(t, depth_m) of the last accepted point."""

    @classmethod
    def from_workcell(cls, workcell: Workcell) -> Localizer:
        """From the workcell's ``localizer`` (None: fov with the Kinect v1's fields of
        view) and ``frame`` (None: the sensor frame is the workcell frame) keys."""
        return cls(
            LocalizerOptions.from_workcell_key(workcell.localizer),
            SensorPose.from_frame_key(workcell.frame),
        )

    def reset(self) -> None:
        """Forget the track: the next point is accepted whatever its depth."""
        self._last = None

    def locate(self, frame: Frame, keypoint: Keypoint) -> Located:
        """The keypoint's position in the workcell frame, or why there is none.

        Raises :class:`ComponentError` when ``pinhole`` has no intrinsics at all (neither
        in the workcell nor from the sensor): that is a configuration mistake, not a
        frame to skip.
        """
        o = self.options
        width, height = frame.size
        u, v = float(keypoint.u), float(keypoint.v)
        if not (math.isfinite(u) and math.isfinite(v)):
            return Located(None, OUTSIDE_IMAGE)
        col, row = math.floor(u + 0.5), math.floor(v + 0.5)
        if not (0 <= col < width and 0 <= row < height):
            return Located(None, OUTSIDE_IMAGE)

        r = o.window_px
        window = frame.depth_mm[max(0, row - r) : row + r + 1, max(0, col - r) : col + r + 1]
        needed = o.min_valid_fraction * window.size
        readings = window[window > 0]
        if readings.size < needed:
            return Located(None, NO_DEPTH)
        low_mm, high_mm = o.min_depth_m * 1000.0, o.max_depth_m * 1000.0
        in_range = readings[(readings >= low_mm) & (readings <= high_mm)]
        if in_range.size < needed:
            return Located(None, OUT_OF_RANGE)
        depth_m = float(np.median(in_range)) / 1000.0

        if self._jumped(frame.t, depth_m):
            return Located(None, DEPTH_JUMP, depth_m)
        sensor_point = self._project(frame, u, v, depth_m)
        world = self._rotation @ sensor_point + self._position
        self._last = (frame.t, depth_m)
        return Located((float(world[0]), float(world[1]), float(world[2])), OK, depth_m)

    def _jumped(self, t: float, depth_m: float) -> bool:
        """Whether ``depth_m`` at ``t`` is too far from the last accepted depth."""
        if self._last is None:
            return False
        last_t, last_depth = self._last
        elapsed = t - last_t
        if elapsed < 0.0 or elapsed > self.options.track_reset_s:
            # Time went backwards (a new recording) or the hand can be anywhere by now.
            self._last = None
            return False
        allowed = self.options.max_depth_jump_m + self.options.max_hand_speed_m_s * elapsed
        return abs(depth_m - last_depth) > allowed

    def _project(self, frame: Frame, u: float, v: float, depth_m: float) -> np.ndarray:
        o = self.options
        if o.method == "fov":
            point = pixel_to_point(u, v, depth_m, "fov", size=frame.size, fov_deg=o.fov_deg)
        else:
            point = pixel_to_point(
                u, v, depth_m, "pinhole", intrinsics=self._intrinsics(frame)
            )
        assert point is not None  # depth_m is positive and finite here
        return point

    def _intrinsics(self, frame: Frame) -> PinholeIntrinsics:
        intrinsics = frame_intrinsics(self.options, frame)
        if intrinsics is not None:
            return intrinsics
        raise ComponentError(
            "localizer: method pinhole needs the camera intrinsics, and neither the "
            "workcell nor the sensor gives them; add fx, fy, cx, cy under localizer: "
            "(a Kinect v1: 525, 525, 319.5, 239.5) or use method: fov"
        )
