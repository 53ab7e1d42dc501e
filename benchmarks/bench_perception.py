"""Perception speed: a 640×480 RGB-D frame to a hand position, per stage, per pose model.

Figures printed, for each pose model, in ms per frame (mean / p50 / p99):
- colour: bgr8 → RGB (``cv2.cvtColor``), what a source of bgr8 images (a ROS bag) pays
  once per frame; the Kinect delivers RGB and pays nothing;
- pose: the pose model's ``detect`` (or the reference's single call);
- localise: median of the valid depths in an 11×11 window at the keypoint,
  ``reachflow.perception.projection.pixel_to_point`` (thesis FOV equations) and the
  sensor → workcell transform; only frames with a keypoint;
- frame: the three together; and the sustained rate, frames / wall time of the loop.

Rows, in one run on the same frames, first the loop time of this machine (a plain
10-million-step Python loop) so that the figures scale to another:
- ``mediapipe-pose`` (full): the component, BlazePose Full tracking from frame to frame;
- the shortcuts against it, on a slow (±16 px over 50 frames) and a fast (±60 px over
  24 frames, up to 16 px a frame) motion: ``every_nth_frame: 2`` (the model on every
  other frame, the rest bridged) and the input downscaled to half size before the
  model; each with its error against the true motion of the photo (its shift is known
  exactly) and against the full model on the same frame;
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
    keypoints: list[Keypoint | None] = field(default_factory=list)
    """The answer for each timed frame, to compare with the full model's."""


def shifts(amplitude: int = 16, cycle: int = CYCLE) -> list[tuple[int, int]]:
    """(du, dv) of the photo in each frame of the cycle: the true motion of the wrist."""
    return [
        (round(amplitude * math.sin(2 * math.pi * k / cycle)),
         round(2 + 2 * math.sin(2 * math.pi * k / (cycle / 2))))
        for k in range(cycle)
    ]


def make_frames(amplitude: int = 16, cycle: int = CYCLE) -> list[tuple[np.ndarray, Frame]]:
    """(bgr8 image as a source would hold it, Frame with depth) for one motion cycle:
    ``amplitude`` px sideways either way over ``cycle`` frames."""
    from reachflow_mediapipe.testing import FRAME_SIZE, PLACEMENT, person_rgb

    width, height = FRAME_SIZE
    rng = np.random.default_rng(4)
    frames = []
    for du, dv in shifts(amplitude, cycle):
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
        row.keypoints.append(keypoint)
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
    return direct_blazepose(static=True)


def downscaled_blazepose(
    scale: float,
) -> tuple[Callable[[Frame], Keypoint | None], Callable[[], None]]:
    """The downscaled-input shortcut: BlazePose tracking, on the frame resized by
    ``scale`` (cv2 INTER_AREA, counted in the pose time), keypoint back in frame pixels."""
    return direct_blazepose(static=False, scale=scale)


def direct_blazepose(
    static: bool, scale: float = 1.0
) -> tuple[Callable[[Frame], Keypoint | None], Callable[[], None]]:
    """mediapipe's own API, without reachflow around it: (detect, close)."""
    import cv2
    from mediapipe.python.solutions import pose as mp_pose

    solution = mp_pose.Pose(static_image_mode=static, model_complexity=1)
    wrist = mp_pose.PoseLandmark.RIGHT_WRIST

    def detect(frame: Frame) -> Keypoint | None:
        rgb = frame.rgb
        if scale != 1.0:
            rgb = cv2.resize(rgb, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        result = solution.process(rgb)
        if result.pose_landmarks is None:
            return None
        landmark = result.pose_landmarks.landmark[wrist]
        if landmark.visibility < 0.5:
            return None
        width, height = frame.size
        return Keypoint(landmark.x * width - 0.5, landmark.y * height - 0.5, landmark.visibility)

    return detect, solution.close


def loop_seconds(steps: int = 10_000_000) -> float:
    """Wall time of a plain ``steps``-step Python loop: the machine's speed, so a reader
    can scale the figures to another machine (issue 13 quotes 3.5 s for a slow CI box)."""
    start = time.perf_counter()
    total = 0
    for i in range(steps):
        total += i
    return time.perf_counter() - start


PX_TO_MM_AT_1_3_M = 1300.0 * math.tan(math.radians(57 / 2)) / 320
"""Millimetres one pixel spans at 1.3 m on the Kinect's 57° × 640 px (about 2.2 mm)."""


def accuracy(row: Row, full: Row, motion: list[tuple[int, int]]) -> str:
    """The row's keypoints against the truth and against the full model, same frames.

    The photo moves rigidly by a known shift, so a perfect model's keypoint minus the
    frame's shift is one fixed point; that point is taken as the full model's median
    (BlazePose's own idea of where the wrist is), and each keypoint's distance from it,
    after removing its frame's shift, is its error against the true motion. The full
    model's own row gives the floor. Also: the distance to the full model's keypoint on
    the same frame, and how many of the full model's finds the row kept.
    """
    true = [motion[(i + WARM_UP) % len(motion)] for i in range(len(full.keypoints))]
    anchor = np.median(
        [(k.u - du, k.v - dv) for k, (du, dv) in zip(full.keypoints, true, strict=True) if k],
        axis=0,
    )
    to_truth = [
        math.hypot(k.u - du - anchor[0], k.v - dv - anchor[1])
        for k, (du, dv) in zip(row.keypoints, true, strict=True)
        if k is not None
    ]
    pairs = list(zip(row.keypoints, full.keypoints, strict=True))
    to_full = [math.hypot(a.u - b.u, a.v - b.v) for a, b in pairs if a and b]
    wanted = sum(b is not None for _, b in pairs)
    kept = sum(a is not None and b is not None for a, b in pairs)
    if not to_truth:
        return f"{row.label:<34} nothing found where the full model found {wanted}"

    def p50_p99(values: list[float]) -> str:
        return f"{np.percentile(values, 50):5.1f} {np.percentile(values, 99):6.1f}"

    return (
        f"{row.label:<34} {p50_p99(to_truth)} "
        f"({np.percentile(to_truth, 99) * PX_TO_MM_AT_1_3_M:5.1f} mm)   "
        f"{p50_p99(to_full) if to_full else '    -      -'}   kept {kept}/{wanted}"
    )


def tracking_row(
    label: str, frames: list[tuple[np.ndarray, Frame]], count: int, folder: Path, **options: Any
) -> Row:
    """The ``mediapipe-pose`` component with ``options``, over ``frames``."""
    from reachflow_mediapipe import MediapipePose

    model = MediapipePose(options, context_for(folder, "pose_model"))
    model.open()
    try:
        return run_row(label, model.detect, frames, count)
    finally:
        model.close()


def direct_row(
    label: str,
    make: Callable[[], tuple[Callable[[Frame], Keypoint | None], Callable[[], None]]],
    frames: list[tuple[np.ndarray, Frame]],
    count: int,
) -> Row:
    detect, close = make()
    try:
        return run_row(label, detect, frames, count)
    finally:
        close()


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


def print_ratios(full: Row, rows: list[Row]) -> None:
    """Each row's sustained rate against the full model's, measured in the same run."""
    base = len(full.frame) / full.wall_s
    for row in rows:
        rate = len(row.frame) / row.wall_s
        print(f"{row.label} sustains {rate / base:.2f}x the rate of {full.label}")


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
    parser.add_argument("--fast-frames", type=int, default=120,
                        help="frames per row of the fast-motion sequence")
    parser.add_argument(
        "--openpose-frames", type=int, default=3, help="frames for the (slow) openpose row"
    )
    args = parser.parse_args(argv)

    missing = missing_requirement()
    if missing:
        print(f"mediapipe-pose: not installed ({missing}); see plugins/mediapipe/README.md")
        return

    cores = len(os.sched_getaffinity(0))
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"{cores} cores, load average {load}; a 10-million-step Python loop takes "
          f"{loop_seconds():.2f} s here; 640x480 frames, keypoint right_wrist; "
          f"{WARM_UP} warm-up frames per BlazePose row (openpose: none), not counted")
    slow, fast = make_frames(), make_frames(60, 24)
    rows: list[Row | str] = []
    checks: list[tuple[str, list[Row]]] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name, frames, count in (("slow", slow, args.frames), ("fast", fast, args.fast_frames)):
            full = tracking_row(f"{name}: mediapipe-pose (full)", frames, count, folder)
            shortcuts = [
                tracking_row(f"{name}: every_nth_frame 2", frames, count, folder,
                             every_nth_frame=2),
                direct_row(f"{name}: input downscaled to 1/2",
                           lambda: downscaled_blazepose(0.5), frames, count),
            ]
            rows += [full, *shortcuts]
            checks.append((name, [full, *shortcuts]))
        rows.append(direct_row("BlazePose static_image_mode, direct", static_blazepose, slow,
                               args.frames))
        openpose = openpose_model(folder)
        if openpose is None:
            rows.append("openpose: not installed")
        else:
            try:
                rows.append(
                    run_row("openpose (random weights, 368 rows)", openpose.detect, slow,
                            args.openpose_frames, warm_up=0)
                )
            finally:
                openpose.close()
    print_table(rows)
    for _, group in checks:
        print_ratios(group[0], group[1:])
    reference = next(r for r in rows if isinstance(r, Row) and "static" in r.label)
    print_ratios(checks[0][1][0], [reference])
    print("found: frames with a keypoint above the model's threshold (openpose: random "
          "weights find nothing meaningful); localise and its figures count only those.")
    print("\naccuracy against the full model on the same frames (slow: ±16 px over 50 "
          "frames, up to 2 px a frame; fast: ±60 px over 24 frames, up to 16 px a frame):")
    print(f"{'px error p50 p99 (p99 at 1.3 m)':<34} {'to true motion':>26}   "
          f"{'to the full model':>13}")
    for (_, group), motion in zip(checks, (shifts(), shifts(60, 24)), strict=True):
        for row in group:
            print(accuracy(row, group[0], motion))


if __name__ == "__main__":
    main()
