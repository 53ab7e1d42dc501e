"""Which joint state a pendant program heads for: register value, or joint direction."""

from __future__ import annotations

import numpy as np
from reachflow_ur.rtde_state import PLAYING, RtdeSample
from reachflow_ur.targets import MatchedTargets, RegisterTargets
from ur_test_support import HOME, JOINT_STATES, QC1_IN, QC2_IN


def sample(q=HOME, qd=(0.0,) * 6, register=None) -> RtdeSample:
    return RtdeSample(0.0, tuple(q), tuple(qd), PLAYING, register=register)


def towards(start, goal, speed=0.5) -> tuple[float, ...]:
    d = np.subtract(goal, start)
    return tuple(speed * d / np.linalg.norm(d))


def test_register_value_indexes_the_joint_states_in_file_order() -> None:
    warnings: list[str] = []
    targets = RegisterTargets(list(JOINT_STATES), warnings.append)
    assert targets.update(sample(register=1)) == "qc1_in"
    assert targets.update(sample(register=0)) == "home"
    assert targets.update(sample(register=-1)) is None
    assert warnings == []


def test_register_value_out_of_range_means_no_target_and_is_reported_once() -> None:
    warnings: list[str] = []
    targets = RegisterTargets(list(JOINT_STATES), warnings.append)
    assert targets.update(sample(register=7)) is None
    assert targets.update(sample(register=7)) is None
    assert len(warnings) == 1
    assert "7" in warnings[0] and "0–2" in warnings[0]


def test_matching_follows_the_direction_of_travel() -> None:
    targets = MatchedTargets(JOINT_STATES)
    assert targets.update(sample(HOME, towards(HOME, QC1_IN))) == "qc1_in"
    assert targets.update(sample(HOME, towards(HOME, QC2_IN))) == "qc2_in"
    # Half-way back from qc2_in to home the velocity points at home.
    midway = tuple(np.add(QC2_IN, HOME) / 2)
    assert targets.update(sample(midway, towards(QC2_IN, HOME))) == "home"


def test_standing_still_keeps_the_last_target_and_starts_at_the_pose_it_rests_on() -> None:
    targets = MatchedTargets(JOINT_STATES)
    assert targets.update(sample(QC1_IN)) == "qc1_in"  # at rest on a pose at start
    assert targets.update(sample(QC1_IN, towards(QC1_IN, QC2_IN))) == "qc2_in"
    assert targets.update(sample(QC2_IN)) == "qc2_in"  # arrived and stopped: still there


def test_the_last_hair_of_a_move_keeps_its_target() -> None:
    targets = MatchedTargets(JOINT_STATES, arrived_rad=0.01)
    assert targets.update(sample(HOME, towards(HOME, QC2_IN))) == "qc2_in"
    almost = tuple(np.asarray(QC2_IN) - 0.005 * np.asarray(towards(HOME, QC2_IN), float) / 0.5)
    assert targets.update(sample(almost, towards(HOME, QC2_IN))) == "qc2_in"


def test_resting_between_poses_at_start_is_no_target() -> None:
    midway = tuple(np.add(QC1_IN, HOME) / 2)
    assert MatchedTargets(JOINT_STATES).update(sample(midway)) is None


def test_several_poses_on_one_line_name_the_nearest_ahead() -> None:
    mid = tuple(np.add(HOME, QC1_IN) / 2)
    targets = MatchedTargets({**JOINT_STATES, "mid": mid})
    assert targets.update(sample(HOME, towards(HOME, QC1_IN))) == "mid"
    # Past mid, only qc1_in is ahead.
    beyond = tuple(np.add(mid, QC1_IN) / 2)
    assert targets.update(sample(beyond, towards(HOME, QC1_IN))) == "qc1_in"


def test_a_move_along_no_pose_direction_has_no_target() -> None:
    wrist_only = (0.0, 0.0, 0.0, 0.0, 0.0, 0.5)  # no joint state differs from home in joint 6
    assert MatchedTargets(JOINT_STATES).update(sample(HOME, wrist_only)) is None
