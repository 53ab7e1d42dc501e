"""Pose arithmetic: roll-pitch-yaw both ways, composing and inverting, the Kabsch fit."""

from __future__ import annotations

import numpy as np
import pytest

from reachflow.calibration.rigid import (
    RigidTransform,
    fit_rigid,
    mean_rotation,
    rotation_angle_deg,
    rpy_deg_from_rotation,
)
from reachflow.perception.projection import SensorPose, rotation_from_rpy_deg


@pytest.mark.parametrize(
    "rpy", [(0, 0, 0), (10, -20, 30), (-170, 45, 179), (5, 89.9, -60), (0, -89.99, 120)]
)
def test_rpy_read_back_from_the_matrix_gives_the_same_rotation(rpy) -> None:
    rotation = rotation_from_rpy_deg(rpy)
    back = rpy_deg_from_rotation(rotation)
    assert rotation_angle_deg(rotation, rotation_from_rpy_deg(back)) < 1e-6
    if abs(rpy[1]) < 89:
        assert back == pytest.approx(rpy, abs=1e-9)


def test_looking_straight_down_puts_the_whole_turn_into_yaw() -> None:
    rotation = rotation_from_rpy_deg((30, 90, 10))  # roll and yaw turn about one axis here
    roll, pitch, yaw = rpy_deg_from_rotation(rotation)
    assert roll == 0.0 and pitch == pytest.approx(90)
    assert rotation_angle_deg(rotation, rotation_from_rpy_deg((roll, pitch, yaw))) < 1e-6


def test_a_transform_matches_the_frame_keys_sensor_pose() -> None:
    pose = SensorPose((0.4, -1.2, 1.5), (3.0, 24.0, 91.0))
    transform = RigidTransform.from_position_rpy(pose.position, pose.rpy_deg)
    point = np.array([1.3, 0.2, -0.4])
    assert transform.apply(point) == pytest.approx(pose.to_workcell(point))
    assert transform.inverse().apply(point) == pytest.approx(pose.to_sensor(point))
    assert (transform @ transform.inverse()).apply(point) == pytest.approx(point)


def test_kabsch_recovers_a_known_transform_through_noise() -> None:
    rng = np.random.default_rng(7)
    truth = RigidTransform.from_position_rpy((0.8, -0.3, 0.72), (1.0, -2.0, 35.0))
    source = rng.uniform(-0.6, 0.6, size=(8, 3))
    target = truth.apply(source) + rng.normal(0.0, 0.002, size=source.shape)
    fit = fit_rigid(source, target)
    assert np.linalg.norm(fit.translation - truth.translation) < 0.003
    assert rotation_angle_deg(fit.rotation, truth.rotation) < 0.5
    assert np.linalg.det(fit.rotation) == pytest.approx(1.0)


def test_kabsch_never_returns_a_mirror_image() -> None:
    source = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    mirrored = source * np.array([1, 1, -1.0])  # no rotation maps one onto the other
    assert np.linalg.det(fit_rigid(source, mirrored).rotation) == pytest.approx(1.0)


def test_the_mean_of_rotations_near_each_other_is_between_them() -> None:
    a, b = rotation_from_rpy_deg((0, 0, 10)), rotation_from_rpy_deg((0, 0, 14))
    assert rotation_angle_deg(mean_rotation([a, b]), rotation_from_rpy_deg((0, 0, 12))) < 1e-3
