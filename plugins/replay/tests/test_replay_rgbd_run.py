"""RGB-D replays through ``reachflow run``: a bag and a recording of a red marker.

A marker moves along a row of a 64×48 image over a flat wall 1 m away; with the
``colour-marker`` pose model and pinhole intrinsics f = 60 px, cx = 31.5, cy = 23.5 (the
workcell's, which are also the bag's CameraInfo) the hand is at x = 1 m,
y = -(u - 31.5)/60 m, z = -(v - 23.5)/60 m in the sensor frame, which is the workcell
frame without a ``frame:`` key.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from replay_rgbd_support import (
    CAMERA_INFO,
    COLOR_TOPIC,
    DEPTH_TOPIC,
    INFO_TOPIC,
    PERIOD_NS,
    T0_NS,
    Message,
    Messages,
    write_bag,
)

from reachflow.cli import main
from reachflow.perception.frames import Frame
from reachflow.perception.recording import FrameRecorder

W, H = 64, 48
F, CX, CY = 60.0, 31.5, 23.5
FRAMES = 12
MISSING_DEPTH = (3, 7)
"""Two depth images never made it into the bag: 2 of 12 colour frames (17 %) unpaired."""

WORKCELL = """\
reachflow: 1
name: rgbd-bench
sensor: {{type: replay, {recording}}}
pose_model: {{type: colour-marker, min_pixels: 4}}
localizer: {{method: pinhole, fx: 60, fy: 60, cx: 31.5, cy: 23.5}}
areas:
  N: {{center: [1.0, 0.0, 0.0], radius: 0.05, height: 0.10}}
prediction: {{learn: frozen}}
outputs:
  - {{type: event-log, path: run.jsonl, hands: true}}
"""


def marker_frame(i: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Frame ``i``: a 4×4 red marker centred on pixel (u, v) = (20 + 2i + 1.5, 23.5)."""
    rgb = np.full((H, W, 3), 40, dtype=np.uint8)
    u0 = 20 + 2 * i
    rgb[22:26, u0 : u0 + 4] = (255, 0, 0)
    depth = np.full((H, W), 1000, dtype=np.uint16)
    return rgb, depth, u0 + 1.5


def expected_y(u: float) -> float:
    return -(u - CX) / F


def run(folder: Path, recording: str) -> list[dict]:
    cell = folder / "cell.yaml"
    cell.write_text(WORKCELL.format(recording=recording))
    status = main(["run", str(cell)])
    assert status == 0
    return [json.loads(line) for line in (folder / "run.jsonl").read_text().splitlines()]


def test_a_bag_replays_through_the_whole_perception_chain(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    build = Messages("ros1")
    info = build.camera_info(T0_NS, F, F, CX, CY)
    info.width, info.height = W, H
    messages = [Message(INFO_TOPIC, CAMERA_INFO, T0_NS, info)]
    for i in range(FRAMES):
        rgb, depth, _ = marker_frame(i)
        stamp = T0_NS + i * PERIOD_NS
        messages.append(
            Message(
                COLOR_TOPIC,
                "sensor_msgs/msg/Image",
                stamp + 1_000_000,
                build.image(stamp, rgb, "rgb8"),
            )
        )
        if i not in MISSING_DEPTH:
            messages.append(
                Message(
                    DEPTH_TOPIC,
                    "sensor_msgs/msg/Image",
                    stamp + 9_000_000,
                    build.image(stamp + 4_000_000, depth, "16UC1"),
                )
            )
    write_bag(tmp_path / "session.bag", "ros1", messages)

    events = run(tmp_path, "bag: session.bag")
    assert "Traceback" not in capsys.readouterr().err
    hands = [e for e in events if e["type"] == "hand"]
    paired = [i for i in range(FRAMES) if i not in MISSING_DEPTH]
    assert len(hands) == len(paired)
    for i, hand in zip(paired, hands, strict=True):
        assert hand["t"] == pytest.approx(i * PERIOD_NS / 1e9, abs=1e-6)  # clock from 0
        x, y, z = hand["position"]
        assert (x, y, z) == pytest.approx((1.0, expected_y(marker_frame(i)[2]), 0.0), abs=1e-6)
    warnings = [e for e in events if e["type"] == "warning"]
    assert len(warnings) == 1
    assert "dropped 2 of 12 colour images (17%)" in warnings[0]["message"]
    summary = events[-1]
    assert summary["type"] == "summary"
    assert (summary["frames_paired"], summary["color_dropped"], summary["depth_dropped"]) == (
        10,
        2,
        0,
    )


def test_a_recording_replays_with_its_own_times(tmp_path: Path) -> None:
    with FrameRecorder(tmp_path / "rec", sensor_type="kinect") as recorder:
        for i in range(6):
            rgb, depth, _ = marker_frame(i)
            recorder.write(Frame(3.0 + 0.1 * i, rgb, depth, seq=i))
    events = run(tmp_path, "frames: rec")
    hands = [e for e in events if e["type"] == "hand"]
    assert [round(h["t"], 6) for h in hands] == [3.0, 3.1, 3.2, 3.3, 3.4, 3.5]
    assert hands[5]["position"][1] == pytest.approx(expected_y(marker_frame(5)[2]), abs=1e-6)
    assert events[-1]["frames_replayed"] == 6
