"""Perception speed: a 640×480 RGB-D frame to a hand position, per stage, per pose model.

Figures printed, for each pose model, in ms per frame (mean / p50 / p99):
- colour: bgr8 → RGB (``cv2.cvtColor``), what a source of bgr8 images (a ROS bag) pays
  once per frame; the Kinect delivers RGB and pays nothing;
- pose: the pose model's ``detect`` (or the reference's single call);
- localise: median of the valid depths in an 11×11 window at the keypoint,
  ``reachflow.perception.projection.pixel_to_point`` (thesis FOV equations) and the
  sensor → workcell transform; only frames with a keypoint;
- frame: the three together; and the sustained rate, frames / wall time of the loop.

Rows, in one run on the same frames:
- ``mediapipe-pose``: the component, BlazePose Full tracking from frame to frame;
- BlazePose with ``static_image_mode=True`` called directly, detector and landmark network
  on every frame: the no-tracking reference (what the component would cost without
  tracking, and without reachflow around it);
- ``openpose`` (plugins/openpose, CMU layout, 6 stages, 368 rows, random weights so only
  its speed means anything), on 3 frames (``--openpose-frames``): it is two orders of
  magnitude slower. Printed as "not installed" when reachflow_openpose is missing.

The frames: scikit-image's astronaut photo (a real person, shipped in its wheel) in a
640×480 frame, moving up to ±16 px sideways and a few px down on a 50-frame cycle, with
synthetic depth (the photo at 1.3 m before a wall at 2.2 m, 3 % holes). The machine has
2 cores shared with other work: run it on a quiet machine for figures to quote.

Run: ``python benchmarks/bench_perception.py [--frames N]`` (default 240 per BlazePose row;
``make bench`` runs every benchmark; about 45 s on the 2-core machine); needs
plugins/mediapipe installed with its test extra (scikit-image), else it says so and stops.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from reachflow.perception.frames import Frame, Keypoint
from reachflow.perception.projection import SensorPose, pixel_to_point

CYCLE = 50
"""Distinct frames of the motion cycle (held in memory: 50 × 1.5 MB)."""
WARM_UP = 3
"""Frames each BlazePose row processes before timing (openpose: none; at seconds a frame,
its first-call set-up is lost in the noise)."""
WINDOW_HALF = 5
"""The depth window is (2 × 5 + 1)² = 11 × 11 pixels."""
STATS_WIDTH = 20
SENSOR_POSE = SensorPose((0.0, 0.0, 1.0), (0.0, 6.0, 0.0))


@dataclass
class Row:
    """The per-frame stage times (ms) of one pose model over the sequence."""

    label: str
    colour: list[float] = field(default_factory=list)
    pose: list[float] = field(default_factory=list)
    localise: list[float] = field(default_factory=list)
    frame: list[float] = field(default_factory=list)
    found: int = 0
    located: int = 0
    wall_s: float = 0.0


def make_frames() -> list[tuple[np.ndarray, Frame]]:
    """(bgr8 image as a source would hold it, Frame with depth) for one motion cycle."""
    from reachflow_mediapipe.testing import FRAME_SIZE, PLACEMENT, person_rgb

    width, height = FRAME_SIZE
    rng = np.random.default_rng(4)
    frames = []
    for k in range(CYCLE):
        du = round(16 * math.sin(2 * math.pi * k / CYCLE))
        dv = round(2 + 2 * math.sin(2 * math.pi * k / (CYCLE / 2)))
        rgb = person_rgb(du, dv)
        depth = np.full((height, width), 2200, np.uint16)
        u0 = round(PLACEMENT.offset_u) + du
        depth[max(dv, 0) :, max(u0, 0) : u0 + height] = 1300
        depth += rng.integers(0, 10, depth.shape, dtype=np.uint16)
        depth[rng.random(depth.shape) < 0.03] = 0
        frames.append((np.ascontiguousarray(rgb[..., ::-1]), Frame(0.0, rgb, depth)))
    return frames


def locate(frame: Frame, keypoint: Keypoint) -> np.ndarray | None:
    """The keypoint's point in the workcell frame, from the median depth around it."""
    height, width = frame.depth_mm.shape
    r, c = round(keypoint.v), round(keypoint.u)
    window = frame.depth_mm[
        max(r - WINDOW_HALF, 0) : min(r + WINDOW_HALF + 1, height),
        max(c - WINDOW_HALF, 0) : min(c + WINDOW_HALF + 1, width),
    ]
    valid = window[window > 0]
    if valid.size < window.size // 3:
        return None
    point = pixel_to_point(
        keypoint.u, keypoint.v, float(np.median(valid)) / 1000.0, "fov", size=(width, height)
    )
    return None if point is None else SENSOR_POSE.to_workcell(point)


def run_row(
    label: str,
    detect: Callable[[Frame], Keypoint | None],
    frames: list[tuple[np.ndarray, Frame]],
    count: int,
    warm_up: int = WARM_UP,
) -> Row:
    import cv2

    row = Row(label)
    for index in range(warm_up):
        detect(frames[index % len(frames)][1])
    loop_start = time.perf_counter()
    for index in range(count):
        bgr, template = frames[(index + warm_up) % len(frames)]
        t0 = time.perf_counter()
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        frame = Frame(index / 30.0, rgb, template.depth_mm, seq=index)
        t1 = time.perf_counter()
        keypoint = detect(frame)
        t2 = time.perf_counter()
        row.colour.append((t1 - t0) * 1e3)
        row.pose.append((t2 - t1) * 1e3)
        if keypoint is not None:
            row.found += 1
            row.located += locate(frame, keypoint) is not None
            row.localise.append((time.perf_counter() - t2) * 1e3)
        row.frame.append((time.perf_counter() - t0) * 1e3)
    row.wall_s = time.perf_counter() - loop_start
    return row


def context_for(folder: Path, kind: str) -> Any:
    from reachflow.clock import WallClock
    from reachflow.components import ComponentContext
    from reachflow.workcell.model import ComponentConfig, Workcell

    workcell = Workcell(
        path=folder / "bench.yaml",
        name="bench-perception",
        sensor=ComponentConfig("replay", {"frames": "recording"}, "sensor"),
        areas={},
    )
    return ComponentContext(workcell, WallClock(), lambda *a, **k: {}, kind)


def static_blazepose() -> tuple[Callable[[Frame], Keypoint | None], Callable[[], None]]:
    """The no-tracking reference: mediapipe's own API, one independent call per frame."""
    from mediapipe.python.solutions import pose as mp_pose

    solution = mp_pose.Pose(static_image_mode=True, model_complexity=1)
    wrist = mp_pose.PoseLandmark.RIGHT_WRIST

    def detect(frame: Frame) -> Keypoint | None:
        result = solution.process(frame.rgb)
        if result.pose_landmarks is None:
            return None
        landmark = result.pose_landmarks.landmark[wrist]
        if landmark.visibility < 0.5:
            return None
        width, height = frame.size
        return Keypoint(landmark.x * width - 0.5, landmark.y * height - 0.5, landmark.visibility)

    return detect, solution.close


def openpose_model(folder: Path) -> Any | None:
    """The ``openpose`` PoseModel with random CMU-layout weights, opened; None if absent."""
    try:
        from reachflow_openpose.weights import save_random_weights
    except ImportError:
        return None
    from reachflow.host import load_host

    cls = load_host().component_type("pose_model", "openpose")
    if cls is None:
        return None
    weights = save_random_weights(folder / "openpose-random.pth", seed=0)
    model = cls({"weights": str(weights), "threads": 2}, context_for(folder, "pose_model"))
    model.open()
    return model


def stats(values: list[float]) -> str:
    if not values:
        return f"{'-':>{STATS_WIDTH}}"
    arr = np.asarray(values)
    return "/".join(
        f"{v:.1f}" for v in (arr.mean(), np.percentile(arr, 50), np.percentile(arr, 99))
    ).rjust(STATS_WIDTH)


def print_table(rows: list[Row | str]) -> None:
    w = STATS_WIDTH
    print(f"{'ms per frame: mean/p50/p99':<34} {'frames':>6} {'found':>6}  {'colour':>{w}} "
          f"{'pose':>{w}} {'localise':>{w}} {'frame':>{w}} {'Hz':>6}")
    for row in rows:
        if isinstance(row, str):
            print(row)
            continue
        n = len(row.frame)
        print(
            f"{row.label:<34} {n:>6} {row.found:>6}  {stats(row.colour)} {stats(row.pose)} "
            f"{stats(row.localise)} {stats(row.frame)} {n / row.wall_s:6.1f}"
        )


def print_ratios(rows: list[Row]) -> None:
    """How many times the first row's sustained rate each other row's is."""
    if len(rows) < 2:
        return
    base = len(rows[0].frame) / rows[0].wall_s
    for row in rows[1:]:
        rate = len(row.frame) / row.wall_s
        print(f"{rows[0].label} sustains {base / rate:.1f}x the rate of {row.label}")


def missing_requirement() -> str | None:
    """What stops the BlazePose rows from running, or None."""
    import importlib.util

    for module in ("reachflow_mediapipe", "mediapipe", "skimage", "cv2"):
        if importlib.util.find_spec(module) is None:
            return f"no module {module}"
    return None


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=240, help="frames per BlazePose row")
    parser.add_argument(
        "--openpose-frames", type=int, default=3, help="frames for the (slow) openpose row"
    )
    args = parser.parse_args(argv)

    missing = missing_requirement()
    if missing:
        print(f"mediapipe-pose: not installed ({missing}); see plugins/mediapipe/README.md")
        return
    from reachflow_mediapipe import MediapipePose

    cores = len(os.sched_getaffinity(0))
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"{cores} cores, load average {load}; 640x480 frames, keypoint right_wrist; "
          f"{WARM_UP} warm-up frames per BlazePose row (openpose: none), not counted")
    frames = make_frames()
    rows: list[Row | str] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        model = MediapipePose({}, context_for(folder, "pose_model"))
        model.open()
        try:
            rows.append(run_row("mediapipe-pose (tracking)", model.detect, frames, args.frames))
        finally:
            model.close()

        detect, close = static_blazepose()
        try:
            rows.append(
                run_row("BlazePose static_image_mode, direct", detect, frames, args.frames)
            )
        finally:
            close()

        openpose = openpose_model(folder)
        if openpose is None:
            rows.append("openpose: not installed")
        else:
            try:
                rows.append(
                    run_row("openpose (random weights, 368 rows)", openpose.detect, frames,
                            args.openpose_frames, warm_up=0)
                )
            finally:
                openpose.close()
    print_table(rows)
    print_ratios([row for row in rows if isinstance(row, Row)])
    print("found: frames with a keypoint above the model's threshold (openpose: random "
          "weights find nothing meaningful); localise and its figures count only those.")


if __name__ == "__main__":
    main()
