"""The ``mediapipe-pose`` pose model: BlazePose from MediaPipe 0.10.14, tracking a video.

BlazePose (Bazarevsky et al., 2020) runs in two stages: a detector finds the person,
then a landmark network finds 33 body landmarks inside a crop around them. In video
("tracking") mode the crop of the next frame is derived from this frame's landmarks, so
the detector runs only when the person is lost; that is why it suits a 30 Hz sensor (on
this project's 2-core machine about 20 ms a frame tracking, against about 37 ms when
every frame is detected from scratch; ``benchmarks/bench_perception.py`` measures it).

Only the "Full" landmark model (``model_complexity`` 1) ships inside the mediapipe
wheel; Lite (0) and Heavy (2) would be downloaded from the internet the first time they
are used, which reachflow never does, so they are not offered.

``mediapipe`` is imported in :meth:`MediapipePose.open`, never at module import: a
workcell that does not use this model pays nothing for the plugin being installed.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np

from reachflow.api import (
    ComponentContext,
    ComponentError,
    Frame,
    Keypoint,
    PoseModel,
    Settings,
    option,
)
from reachflow_mediapipe.bridge import Bridge
from reachflow_mediapipe.keypoints import BLAZEPOSE_LANDMARKS, DEFAULT_KEYPOINT, KEYPOINT_NAMES

INSTALL_COMMAND = "pip install --no-deps mediapipe==0.10.14"
"""How mediapipe goes in next to reachflow (plugins/mediapipe/README.md says why --no-deps)."""

SHIPPED_MODELS = (
    "modules/pose_detection/pose_detection.tflite",
    "modules/pose_landmark/pose_landmark_full.tflite",
)
"""The two networks of BlazePose Full, inside the installed ``mediapipe`` package."""

WARM_UP_SIDE = 64
"""Side of the blank image processed in ``open``: the graph loads its networks on its
first image, better before the first real frame than during it."""


class PoseSettings(Settings):
    """The options of one ``mediapipe-pose`` block."""

    keypoint: str = option(
        DEFAULT_KEYPOINT,
        enum=KEYPOINT_NAMES,
        description="Body keypoint to follow, by its COCO name, on the person's own "
        "side: facing the camera, the right wrist is on the image's left. The names are "
        "listed in the plugin's README.",
    )
    min_confidence: float = option(
        0.5,
        minimum=0,
        maximum=1,
        description="Lowest landmark visibility (0-1) at which the keypoint counts; below it "
        "the frame gives no hand position.",
    )
    min_detection_confidence: float = option(
        0.5,
        minimum=0,
        maximum=1,
        description="Lowest person-detector score (0-1) that starts tracking a person.",
    )
    min_tracking_confidence: float = option(
        0.5,
        minimum=0,
        maximum=1,
        description="Lowest landmark-network score (0-1) that keeps tracking; below it the "
        "next frame runs the person detector again.",
    )
    every_nth_frame: int = option(
        1,
        minimum=1,
        maximum=4,
        description="Run BlazePose on one frame in this many; the frames between get the "
        "wrist where the last two answers say it is heading (depth is still read there). "
        "1 runs the full model on every frame; benchmarks/bench_perception.py measures "
        "what 2 saves and costs.",
    )
    model_complexity: Literal[1] = option(
        1,
        description="Only BlazePose Full (1) ships inside the mediapipe wheel; Lite "
        "(0) and Heavy (2) would be downloaded at run time, which reachflow never does.",
    )


class MediapipePose(PoseModel):
    """BlazePose Full on the CPU, in tracking mode: one keypoint per frame, or None."""

    type_name = "mediapipe-pose"
    description = (
        "BlazePose (MediaPipe 0.10.14, Full model) on the CPU: finds one body keypoint, "
        "tracking the person from frame to frame."
    )
    Settings = PoseSettings
    settings: PoseSettings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self._landmark = BLAZEPOSE_LANDMARKS[self.settings.keypoint]
        self._pose: Any = None
        self._bridge = Bridge(self.settings.every_nth_frame)

    def open(self) -> None:
        """Build and start the BlazePose graph (its two networks load here)."""
        if self._pose is not None:
            return
        self._bridge = Bridge(self.settings.every_nth_frame)
        solution = _import_blazepose()
        # protobuf 4.25 warns once per process about an API mediapipe 0.10.14 calls on
        # every frame; the warning is mediapipe's business, not the operator's.
        warnings.filterwarnings(
            "ignore", message=r"SymbolDatabase\.GetPrototype\(\) is deprecated",
            category=UserWarning,
        )
        s = self.settings
        try:
            self._pose = solution.Pose(
                static_image_mode=False,
                model_complexity=s.model_complexity,
                smooth_landmarks=True,
                enable_segmentation=False,
                min_detection_confidence=s.min_detection_confidence,
                min_tracking_confidence=s.min_tracking_confidence,
            )
            self._pose.process(np.zeros((WARM_UP_SIDE, WARM_UP_SIDE, 3), np.uint8))
        except (RuntimeError, ValueError) as exc:
            self.close()
            raise ComponentError(
                f"BlazePose could not start ({_one_line(exc)}); reinstall mediapipe with "
                f"`{INSTALL_COMMAND}`"
            ) from None

    def detect(self, frame: Frame) -> Keypoint | None:
        """The keypoint in pixels of ``frame`` (pixel centres at integers, as everywhere
        in reachflow), or None: no person, the landmark's visibility below
        ``min_confidence``, or the landmark guessed outside the image (BlazePose
        extrapolates limbs cut off by the image border; no depth could be read there).
        With ``every_nth_frame`` above 1, frames the model skips are bridged (bridge.py)."""
        if self._pose is None:
            raise RuntimeError("MediapipePose.detect() called before open() or after close()")
        if not self._bridge.wants_model():
            return self._bridge.bridged(frame.t, frame.size)
        keypoint = self._model(frame)
        self._bridge.observed(frame.t, keypoint)
        return keypoint

    def _model(self, frame: Frame) -> Keypoint | None:
        rgb = frame.rgb
        if rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ComponentError(
                f"frame {frame.seq} has shape {rgb.shape}; the sensor must deliver RGB "
                "images of shape (height, width, 3)"
            )
        try:
            result = self._pose.process(np.ascontiguousarray(rgb, dtype=np.uint8))
        except (RuntimeError, ValueError) as exc:
            raise ComponentError(
                f"BlazePose failed on frame {frame.seq}: {_one_line(exc)}"
            ) from None
        if result.pose_landmarks is None:
            return None
        landmark = result.pose_landmarks.landmark[self._landmark]
        confidence = float(landmark.visibility)
        if not confidence >= self.settings.min_confidence:  # NaN gives None too
            return None
        width, height = frame.size
        # MediaPipe's 0..1 spans the image's outer edges: pixel i's centre is (i + 0.5) / W.
        u = float(landmark.x) * width - 0.5
        v = float(landmark.y) * height - 0.5
        inside = -0.5 <= u <= width - 0.5 and -0.5 <= v <= height - 0.5
        if not (inside and math.isfinite(u) and math.isfinite(v)):
            return None
        return Keypoint(u, v, confidence)

    def close(self) -> None:
        """Stop the graph and free its networks; safe after a failed open, and twice."""
        pose, self._pose = self._pose, None
        if pose is not None:
            pose.close()


def _import_blazepose() -> Any:
    """``mediapipe.python.solutions.pose``, or a ComponentError that says how to install."""
    try:
        from mediapipe.python.solutions import pose
    except Exception as exc:  # ImportError, or protobuf >= 5 failing inside mediapipe
        raise ComponentError(
            f"mediapipe cannot be imported ({_one_line(exc)}); install it with "
            f"`{INSTALL_COMMAND}` next to the reachflow-mediapipe plugin's own dependencies "
            "(plugins/mediapipe/README.md)"
        ) from None
    root = Path(pose.__file__).resolve().parents[2]
    missing = [name for name in SHIPPED_MODELS if not (root / name).is_file()]
    if missing:
        raise ComponentError(
            f"the installed mediapipe ({root}) lacks {', '.join(missing)}; reachflow never "
            f"downloads models: install the release that ships them, `{INSTALL_COMMAND}`"
        )
    return pose


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= 200 else text[:197] + "..."
