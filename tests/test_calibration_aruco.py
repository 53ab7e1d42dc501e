"""The sensor's pose from rendered ArUco markers at known poses: warped bitmaps with blur,
noise and perspective, solved as ``teach frame`` solves them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reachflow.calibration.aruco import (
    SENSOR_FROM_OPENCV,
    detect_markers,
    marker_corners_3d,
    project,
)
from reachflow.calibration.rigid import RigidTransform, rotation_angle_deg
from reachflow.calibration.sensor_pose import (
    FrameRefused,
    MarkerSpec,
    estimate_sensor_pose,
)
from reachflow.calibration.synthetic import PlacedMarker, looking_at, render_markers
from reachflow.perception.frames import Frame
from reachflow.perception.projection import KINECT_V1

SIZE_M = 0.15
FLAT = PlacedMarker(0, SIZE_M, RigidTransform.identity())
SPEC = MarkerSpec("4X4_50", None, SIZE_M)


def sensor_at(distance: float, elevation_deg: float, azimuth_deg: float = 20.0,
              roll_deg: float = 4.0) -> RigidTransform:
    """A sensor ``distance`` from the marker's centre, that high above the table."""
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    eye = distance * np.array([-math.cos(e) * math.cos(a), -math.cos(e) * math.sin(a),
                               math.sin(e)])
    return looking_at(eye, [0.04, -0.03, 0.0], roll_deg)


def frames(sensor: RigidTransform, markers=(FLAT,), count: int = 8, seed: int = 0,
           dictionary: str = "4X4_50", **render) -> list[Frame]:
    rng = np.random.default_rng(seed)
    options = {"noise_grey": 3.0, "blur_px": 0.8, **render}
    out = []
    for i in range(count):
        rgb = render_markers(sensor, KINECT_V1, list(markers), dictionary, rng, **options)
        out.append(Frame(i / 30.0, rgb, np.zeros(rgb.shape[:2], np.uint16), KINECT_V1, i))
    return out


def intrinsics(frame: Frame):
    return frame.intrinsics


def errors(estimate, truth: RigidTransform) -> tuple[float, float]:
    return (float(np.linalg.norm(estimate.sensor.translation - truth.translation)),
            rotation_angle_deg(estimate.sensor.rotation, truth.rotation))


@pytest.mark.parametrize(("distance", "elevation"), [(1.0, 55.0), (1.5, 40.0), (2.0, 35.0)])
def test_the_sensor_pose_is_recovered_within_5_mm_and_half_a_degree(distance, elevation):
    truth = sensor_at(distance, elevation)
    estimate = estimate_sensor_pose(frames(truth), SPEC, intrinsics)
    position_error, angle_error = errors(estimate, truth)
    assert position_error < 0.005 and angle_error < 0.5
    assert estimate.seen == estimate.frames == 8
    assert estimate.problems() == []
    assert estimate.reprojection_px < 0.5 and estimate.spread_m < 0.005


def test_the_refined_corners_are_a_small_fraction_of_a_pixel_from_the_truth():
    truth = sensor_at(1.5, 40.0)
    image = frames(truth, count=1, noise_grey=0.0)[0].rgb
    in_sensor = truth.inverse() @ FLAT.pose
    in_opencv = RigidTransform(SENSOR_FROM_OPENCV.T @ in_sensor.rotation,
                               SENSOR_FROM_OPENCV.T @ in_sensor.translation)
    true_corners = project(in_opencv, marker_corners_3d(SIZE_M), KINECT_V1)
    (sighting,) = detect_markers(image)
    assert sighting.refined
    assert np.linalg.norm(sighting.corners - true_corners, axis=1).max() < 0.1


def test_a_marker_placed_in_the_workcell_gives_the_sensor_in_the_workcell():
    marker_pose = RigidTransform.from_position_rpy((0.6, -0.2, 0.74), (0.0, 0.0, 30.0))
    truth = looking_at([-0.5, -0.9, 1.6], [0.62, -0.18, 0.74], 2.0)
    placed = PlacedMarker(0, SIZE_M, marker_pose)
    estimate = estimate_sensor_pose(frames(truth, [placed]), SPEC, intrinsics, marker_pose)
    position_error, angle_error = errors(estimate, truth)
    assert position_error < 0.005 and angle_error < 0.5


def test_several_markers_need_an_id_and_the_chosen_one_is_used():
    truth = sensor_at(1.5, 45.0)
    other_pose = RigidTransform.from_position_rpy((0.3, 0.25, 0.0), (0.0, 0.0, -15.0))
    markers = [PlacedMarker(3, SIZE_M, RigidTransform.identity()),
               PlacedMarker(7, SIZE_M, other_pose)]
    seen = frames(truth, markers, count=4)
    with pytest.raises(FrameRefused, match=r"several 4X4_50 markers are in view \(ids 3, 7\)"):
        estimate_sensor_pose(seen, SPEC, intrinsics)
    chosen = MarkerSpec("4X4_50", 7, SIZE_M)
    estimate = estimate_sensor_pose(seen, chosen, intrinsics, other_pose)
    assert estimate.marker_id == 7
    position_error, angle_error = errors(estimate, truth)
    assert position_error < 0.005 and angle_error < 0.5


def test_a_marker_of_another_dictionary_is_named_with_the_fix():
    seen = frames(sensor_at(1.2, 50.0), count=2, dictionary="6X6_250")
    with pytest.raises(FrameRefused, match=r"no 4X4_50 marker .* a 6X6_250 marker \(id 0\) is "
                                           r"in view: give --dictionary 6X6_250"):
        estimate_sensor_pose(seen, SPEC, intrinsics)


def test_a_marker_half_out_of_view_is_not_seen():
    truth = sensor_at(1.5, 40.0)
    # Turn the sensor about its z axis until the marker's centre is on the image's left
    # edge (u = 0, which looks along +y of the sensor at half the field of view).
    x, y, _ = truth.inverse().apply([0.0, 0.0, 0.0])
    yaw = math.degrees(math.atan2(y, x) - math.atan(KINECT_V1.cx / KINECT_V1.fx))
    turn = RigidTransform.from_position_rpy((0, 0, 0), (0.0, 0.0, yaw))
    aside = RigidTransform(truth.rotation @ turn.rotation, truth.translation)
    in_sensor = aside.inverse() @ FLAT.pose
    in_opencv = RigidTransform(SENSOR_FROM_OPENCV.T @ in_sensor.rotation,
                               SENSOR_FROM_OPENCV.T @ in_sensor.translation)
    corners = project(in_opencv, marker_corners_3d(SIZE_M), KINECT_V1)
    assert (corners[:, 0] < 0).sum() == 2 and abs(corners[:, 0].mean()) < 10  # half out
    with pytest.raises(FrameRefused, match=r"no 4X4_50 marker in 3 frames: put the whole marker"):
        estimate_sensor_pose(frames(aside, count=3), SPEC, intrinsics)


def test_a_marker_seen_in_fewer_than_half_the_frames_is_refused():
    truth = sensor_at(1.5, 40.0)
    seen = frames(truth, count=2) + frames(truth, markers=(), count=3, seed=1)
    with pytest.raises(FrameRefused, match="seen in only 2 of 5 frames"):
        estimate_sensor_pose(seen, SPEC, intrinsics)


def test_a_sensor_that_moved_during_the_frames_is_refused_by_its_spread_and_reprojection():
    a = sensor_at(1.5, 40.0)
    b = RigidTransform(a.rotation @ RigidTransform.from_position_rpy((0, 0, 0), (0, 1.0, 0))
                       .rotation, a.translation + np.array([0.0, 0.02, 0.0]))
    seen = frames(a, count=3) + frames(b, count=3, seed=1)
    problems = estimate_sensor_pose(seen, SPEC, intrinsics).problems()
    assert any("reprojection error" in p for p in problems)
    assert any("position spreads" in p for p in problems)


def test_a_marker_too_small_in_the_image_is_warned_about():
    grazing = estimate_sensor_pose(frames(sensor_at(2.0, 25.0), count=3), SPEC, intrinsics)
    assert any("squares are" in w for w in grazing.warnings())
    assert estimate_sensor_pose(frames(sensor_at(1.5, 40.0), count=3), SPEC,
                                intrinsics).warnings() == []
