"""The conflict judge: pause, yield, carry on or slow, from where the arm is and passes.

Poses come from the default demo's geometry (see tests/test_sweep.py): ``home`` is clear
of every slot, each slot pose is inside its own area. Positions along a segment are
given as fractions of the joint-space line, as the robot backends move.
"""

from __future__ import annotations

import numpy as np
import pytest

from reachflow.arm_model import URArm
from reachflow.conflicts import ArmMotion, ConflictJudge, Reaction
from reachflow.holds import Hold, HoldCause
from reachflow.sweep import SweepModel
from reachflow.workcell.model import ReactionConfig
from tests.test_sweep import DEMO


@pytest.fixture(scope="module")
def cell():
    from reachflow.host import load_host
    from reachflow.workcell import check_workcell

    return check_workcell(DEMO, load_host()).workcell


def judge_for(cell, **config) -> ConflictJudge:
    config.setdefault("retreat", True)
    critical = [a for a in cell.areas.values() if a.critical]
    sweep = SweepModel(URArm((1.35, 0.0, 0.72)), critical)
    return ConflictJudge(sweep, cell.joint_states, ReactionConfig.from_options(config),
                         [a.name for a in critical])


def along(cell, start: str, end: str, fraction: float) -> np.ndarray:
    q0, q1 = np.array(cell.joint_states[start]), np.array(cell.joint_states[end])
    return q0 + fraction * (q1 - q0)


def predicted(area: str) -> dict[str, Hold]:
    return {area: Hold(HoldCause.PREDICTED_REACH, f"predicted reach to {area}", area)}


def arm(cell, start, end, at, stops_at, ahead=None) -> ArmMotion:
    return ArmMotion(along(cell, start, end, at), along(cell, start, end, stops_at),
                     ahead or [end], start)


def test_an_arm_that_can_stop_short_of_the_held_slot_pauses(cell):
    conflict = judge_for(cell).judge(predicted("QC1_in"), arm(cell, "home", "qc1_in", 0.1, 0.2))
    assert conflict.reaction is Reaction.PAUSE


def test_an_arm_too_close_to_stop_outside_the_slot_retreats_to_where_it_came_from(cell):
    conflict = judge_for(cell).judge(predicted("QC1_in"), arm(cell, "home", "qc1_in", 0.8, 1.0))
    assert conflict.reaction is Reaction.YIELD
    assert conflict.retreat_to == "home"


def test_without_retreat_an_arm_too_close_to_stop_pauses(cell):
    judge = judge_for(cell, retreat=False)
    conflict = judge.judge(predicted("QC1_in"), arm(cell, "home", "qc1_in", 0.8, 1.0))
    assert conflict.reaction is Reaction.PAUSE


def test_an_arm_leaving_the_held_slot_carries_on(cell):
    # Braking would leave it standing in the slot the hand is heading for.
    conflict = judge_for(cell).judge(predicted("QC1_in"), arm(cell, "qc1_in", "home", 0.05, 0.1))
    assert conflict.reaction is Reaction.CONTINUE


def test_a_held_area_far_from_the_segment_asks_nothing(cell):
    conflict = judge_for(cell).judge(predicted("QC1_out"), arm(cell, "home", "qc2_in", 0.5, 0.6))
    assert conflict.reaction is Reaction.NONE


def test_a_conflict_on_a_later_segment_waits_for_the_waypoint(cell):
    # Heading home from product_out, then into qc1_in: judged again at home, where the
    # arm stands still, rather than stopping now, a segment early.
    motion = ArmMotion(along(cell, "product_out", "home", 0.2),
                       along(cell, "product_out", "home", 0.3), ["home", "qc1_in"],
                       "product_out")
    assert judge_for(cell).judge(predicted("QC1_in"), motion).reaction is Reaction.NONE


def test_a_predicted_reach_near_the_path_slows_the_arm(cell):
    # product_in -> home passes QC1_in within a few centimetres (the forearm sweeps by):
    # with a margin below that clearance and a slow band above it, the arm slows.
    path = judge_for(cell)._sweep.segment(cell.joint_states["product_in"],
                                          cell.joint_states["home"])
    closest = path.closest("QC1_in")
    judge = judge_for(cell, margin_m=max(0.0, closest - 0.01), slow_margin_m=closest + 0.1)
    conflict = judge.judge(predicted("QC1_in"), arm(cell, "product_in", "home", 0.0, 0.05))
    assert conflict.reaction is Reaction.SLOW
    hand_in = {"QC1_in": Hold(HoldCause.HAND_IN_AREA, "hand in QC1_in", "QC1_in")}
    # Only a predicted reach slows it; a hand already there is judged by the margin alone.
    assert judge.judge(hand_in, arm(cell, "product_in", "home", 0.0, 0.05)).reaction is (
        Reaction.NONE)


def test_no_retreat_into_a_held_area(cell):
    # Heading qc1_in -> qc1_out with both slots held: backing into qc1_in is no escape.
    held = {**predicted("QC1_out"), **predicted("QC1_in")}
    conflict = judge_for(cell).judge(held, arm(cell, "qc1_in", "qc1_out", 0.9, 1.0))
    assert conflict.reaction is Reaction.PAUSE


def test_a_motion_into_a_held_slot_may_not_start(cell):
    hold = judge_for(cell).judge_start(predicted("QC1_in"), cell.joint_states["home"],
                                       ["qc1_in"])
    assert hold is not None and hold.area == "QC1_in"


def test_a_motion_out_of_a_held_slot_may_start(cell):
    # Waiting would keep the arm standing where the hand is heading.
    assert judge_for(cell).judge_start(predicted("QC2_in"), cell.joint_states["qc2_in"],
                                       ["home", "product_out"]) is None


def arriving(cell, arrives_in: float | None) -> tuple[dict[str, Hold], ArmMotion]:
    """Heading home -> qc1_in at 80 %, braking to rest at the slot, the lead joint moving
    at 1 rad/s; a predicted reach expected ``arrives_in`` seconds from now."""
    q0, q1 = np.array(cell.joint_states["home"]), np.array(cell.joint_states["qc1_in"])
    direction = (q1 - q0) / np.max(np.abs(q1 - q0))
    motion = ArmMotion(along(cell, "home", "qc1_in", 0.8), q1, ["qc1_in"], "home",
                       velocities=direction * 1.0, now=10.0)
    arrives = None if arrives_in is None else 10.0 + arrives_in
    held = {"QC1_in": Hold(HoldCause.PREDICTED_REACH, "predicted reach to QC1_in",
                           "QC1_in", arrives)}
    return held, motion


def test_a_retreat_that_clears_before_the_hand_arrives_is_taken(cell):
    held, motion = arriving(cell, arrives_in=5.0)
    assert judge_for(cell).judge(held, motion).reaction is Reaction.YIELD


def test_a_hand_arriving_before_a_retreat_could_clear_pauses_the_arm_instead(cell):
    # Braking alone takes a while at 1 rad/s; the hand is there in 0.1 s.
    held, motion = arriving(cell, arrives_in=0.1)
    conflict = judge_for(cell).judge(held, motion)
    assert conflict.reaction is Reaction.PAUSE
    assert "the hand arrives before a retreat clears it" in conflict.why
