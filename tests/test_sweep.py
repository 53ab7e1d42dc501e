"""Swept clearances from the arm's capsules to key-areas, and ``critical_map: auto``.

The geometry is the default demo's (workcells/quality-control-sim.yaml): a UR10 whose
base stands at [1.35, 0, 0.72], with slot joint states that put the flange 3 cm above
each slot area's centre. So each slot pose is inside its own area by construction, and
the numbers below follow from that layout, not from this code's output.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reachflow.arm_model import URArm
from reachflow.host import load_host
from reachflow.sweep import SweepModel, auto_critical_map, segment_distance
from reachflow.workcell import check_workcell

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "workcells" / "quality-control-sim.yaml"


@pytest.fixture(scope="module")
def demo():
    result = check_workcell(DEMO, load_host())
    assert result.workcell is not None
    return result.workcell


def sweep_for(workcell) -> SweepModel:
    critical = [a for a in workcell.areas.values() if a.critical]
    return SweepModel(URArm((1.35, 0.0, 0.72)), critical)


def brute_force_distance(p0, p1, q0, q1, n=400) -> float:
    s = np.linspace(0, 1, n)
    a = p0[None] + s[:, None] * (p1 - p0)[None]
    b = q0[None] + s[:, None] * (q1 - q0)[None]
    return float(np.min(np.linalg.norm(a[:, None] - b[None], axis=-1)))


def test_segment_distance_matches_dense_sampling_on_random_segments():
    rng = np.random.default_rng(4)
    for _ in range(200):
        p0, p1, q0, q1 = rng.uniform(-1, 1, (4, 3))
        exact = float(segment_distance(p0, p1, q0, q1))
        # Sampling can only overestimate the true minimum, by at most a step's length.
        sampled = brute_force_distance(p0, p1, q0, q1)
        assert exact <= sampled + 1e-9
        assert sampled - exact < 0.01


def test_segment_distance_handles_points_and_parallel_segments():
    origin = np.zeros(3)
    point = np.array([0.0, 0.5, 0.0])
    x_axis = np.array([1.0, 0.0, 0.0])
    assert segment_distance(point, point, origin, x_axis) == pytest.approx(0.5)
    assert segment_distance(origin, x_axis, point, point) == pytest.approx(0.5)
    shifted = np.array([0.5, 0.2, 0.0])
    assert segment_distance(origin, x_axis, shifted, shifted + x_axis) == pytest.approx(0.2)


def test_each_slot_pose_is_inside_its_own_area_and_clear_of_the_far_station(demo):
    sweep = sweep_for(demo)
    for state, area in [("qc1_in", "QC1_in"), ("qc1_out", "QC1_out"),
                        ("qc2_in", "QC2_in"), ("qc2_out", "QC2_out")]:
        clearance = sweep.clearance_at(np.array(demo.joint_states[state]))
        assert clearance[area][0] < 0, state  # the flange sits 3 cm above the centre
        far = "QC2_in" if state.startswith("qc1") else "QC1_in"
        assert clearance[far][0] > 0.2, state  # 0.8 m across the bench


def test_home_is_clear_of_every_slot(demo):
    clearance = sweep_for(demo).clearance_at(np.array(demo.joint_states["home"]))
    assert all(values[0] > 0.1 for values in clearance.values())


def test_a_segment_into_a_slot_ends_inside_it_and_starts_outside(demo):
    path = sweep_for(demo).segment(demo.joint_states["home"], demo.joint_states["qc1_in"])
    assert path.clearance["QC1_in"][0] > 0.1 and path.clearance["QC1_in"][-1] < 0
    entry = path.first_within("QC1_in", 0.1)
    assert entry is not None and 0 < entry < 1
    assert path.closest("QC1_in", 0.0, entry - 0.05) >= 0.1


def test_auto_map_finds_the_hand_written_map_of_the_demo(demo):
    derived = auto_critical_map(sweep_for(demo), demo.joint_states, margin_m=0.1)
    assert derived == {k: v for k, v in demo.critical_map.items() if v is not None}


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "cell.yaml"
    path.write_text(text)
    return path


CELL = """\
reachflow: 1
name: auto-map
sensor: {{type: replay, positions: hand.csv}}
areas:
  QC1_in: {{center: [0.85, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}}
robot: {robot}
joint_states:
  home: [-0.4225, -2.0967, 2.3337, -1.8078, -1.5708, 1.1483]
  qc1_in: [0.4158, -1.2052, 2.2558, -2.6213, -1.5708, 1.9866]
critical_map: {critical_map}
"""


def test_critical_map_auto_is_resolved_at_validation(tmp_path):
    path = write(tmp_path, CELL.format(
        robot="{type: pybullet, base_position: [1.35, 0.0, 0.72]}", critical_map="auto"))
    result = check_workcell(path, load_host())
    assert result.ok, [str(d) for d in result.errors]
    assert result.workcell.critical_map == {"qc1_in": "QC1_in"}


def test_written_entries_win_over_derived_ones(tmp_path):
    path = write(tmp_path, CELL.format(
        robot="{type: pybullet, base_position: [1.35, 0.0, 0.72]}",
        critical_map="{auto: true, qc1_in: null}"))
    result = check_workcell(path, load_host())
    assert result.ok
    assert result.workcell.critical_map == {"qc1_in": None}


def test_a_moved_base_changes_what_auto_derives(tmp_path):
    # The same joint states with the base a metre away put the arm nowhere near the slot.
    path = write(tmp_path, CELL.format(
        robot="{type: pybullet, base_position: [2.35, 0.0, 0.72]}", critical_map="auto"))
    result = check_workcell(path, load_host())
    assert result.ok
    assert result.workcell.critical_map == {}


def test_auto_with_a_robot_that_has_no_geometry_is_a_located_error(tmp_path):
    path = write(tmp_path, CELL.format(robot="{type: kinematic}", critical_map="auto"))
    result = check_workcell(path, load_host())
    assert not result.ok
    (error,) = result.errors
    assert (error.line, error.key_path) == (10, "critical_map")
    assert "robot type 'kinematic' does not know its arm's geometry" in error.message
    assert "critical_map: {STATE: AREA}" in error.message
