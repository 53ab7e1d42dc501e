"""BlazePose inside a whole run: a recording of a person replayed through `reachflow run`.

The frames are the test photo shifted a few pixels per frame, with a flat depth of
1.5 m, written in the format `reachflow record` writes. The run must find the right
wrist in most frames and place it where the pinhole model puts the wrist pixel at that
depth: in front of the sensor, 1.5 m away, left of the optical axis (the person's right
is the image's left, and the sensor frame's y points left), exactly where the pinhole
model puts the pixel the model found.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from reachflow_mediapipe.testing import person_rgb

from reachflow.host import load_host
from reachflow.perception.frames import Frame
from reachflow.perception.projection import KINECT_V1, pixel_to_point
from reachflow.perception.recording import FrameRecorder
from reachflow.run import Run, RunOptions
from reachflow.workcell import load_workcell

FRAMES = 24
DEPTH_MM = 1500

WORKCELL = """\
reachflow: 1
sensor: {type: replay, frames: recording}
pose_model: {type: mediapipe-pose, keypoint: right_wrist, min_confidence: 0.3}
localizer: {method: pinhole}
areas:
  N: {center: [1.5, 0.0, 0.0], radius: 0.08, height: 0.10}
outputs:
  - {type: event-log, path: events.jsonl, hands: true}
"""


@pytest.fixture(scope="module")
def events(tmp_path_factory: pytest.TempPathFactory) -> list[dict]:
    folder = tmp_path_factory.mktemp("mediapipe-run")
    depth = np.full((480, 640), DEPTH_MM, dtype=np.uint16)
    with FrameRecorder(folder / "recording", sensor_type="test", intrinsics=KINECT_V1) as rec:
        for i in range(FRAMES):
            rec.write(Frame(i / 30.0, person_rgb(du=2 * i), depth, KINECT_V1, i))
    (folder / "cell.yaml").write_text(WORKCELL)
    host = load_host()
    Run(load_workcell(folder / "cell.yaml", host), host, RunOptions()).execute()
    return [json.loads(line) for line in (folder / "events.jsonl").read_text().splitlines()]


def test_every_frame_is_processed_and_most_find_the_wrist(events: list[dict]) -> None:
    summary = events[-1]
    assert summary["frames_processed"] == FRAMES and summary["frames_dropped"] == 0
    assert summary["frame_outcomes"].get("ok", 0) >= 0.75 * FRAMES


def test_the_wrist_is_placed_at_the_depth_left_of_the_axis(events: list[dict]) -> None:
    hands = [(e["t"], e["position"]) for e in events if e["type"] == "hand" and e["position"]]
    assert hands
    points = np.array([p for _, p in hands])
    # x is the depth itself (pinhole: x = d); y > 0 is left of the optical axis.
    np.testing.assert_allclose(points[:, 0], DEPTH_MM / 1000.0, atol=1e-6)
    assert (points[:, 1] > 0.0).all()


def test_the_run_places_each_wrist_pixel_by_the_pinhole_model(events: list[dict]) -> None:
    # The same model on the same frames, called directly: each keypoint pixel, projected
    # at the recorded depth, is exactly the point the run reported for that frame.
    from mediapipe_testing import opened_model

    run = {round(e["t"] * 30): e["position"] for e in events if e["type"] == "hand"}
    with opened_model(keypoint="right_wrist", min_confidence=0.3) as model:
        for i in range(FRAMES):
            depth = np.full((480, 640), DEPTH_MM, dtype=np.uint16)
            keypoint = model.detect(Frame(i / 30.0, person_rgb(du=2 * i), depth, KINECT_V1, i))
            if keypoint is None:
                assert run[i] is None
                continue
            expected = pixel_to_point(
                keypoint.u, keypoint.v, DEPTH_MM / 1000.0, "pinhole", intrinsics=KINECT_V1
            )
            assert run[i] == pytest.approx(list(expected), abs=1e-4)
