"""The hold policy on its own: events and the time in, a Hold with its cause out.

Critical map: qc1 -> QC1, qc2 -> QC2, home -> none. resume_after_s 1.0, hand_lost_s 0.5.
"""

from __future__ import annotations

import pytest

from reachflow.event_records import AreaEvent, HandEvent, PredictionEvent
from reachflow.holds import Hold, HoldCause, HoldPolicy

MAP = {"qc1": "QC1", "qc2": "QC2", "home": None}


def policy(now: float = 0.0) -> HoldPolicy:
    return HoldPolicy(MAP, resume_after_s=1.0, hand_lost_s=0.5, now=now)


def hand(p: HoldPolicy, t: float, position=(0.5, 0.0, 0.8)) -> bool:
    return p.observe(HandEvent(t=t, position=position, confidence=1.0), t)


def predict(p: HoldPolicy, t: float, target: str | None) -> bool:
    return p.observe(PredictionEvent(t=t, origin="N", target=target, scores={}), t)


def area(p: HoldPolicy, t: float, name: str | None) -> bool:
    return p.observe(AreaEvent(t=t, area=name), t)


def test_nothing_is_held_without_a_reason():
    p = policy()
    assert p.hold("qc1", 0.1) is None
    assert p.hold("home", 0.1) is None
    assert p.hold(None, 0.1) is None
    assert p.next_end(0.1) is None


def test_a_standing_decision_holds_its_area_until_withdrawn_and_then_for_the_resume_time():
    p = policy()
    predict(p, 1.0, "QC1")
    assert p.hold("qc1", 5.0) == Hold(HoldCause.PREDICTED_REACH, "predicted reach to QC1", "QC1")
    assert p.hold("qc2", 5.0) is None  # another area's joint state is free
    predict(p, 5.0, None)  # withdrawn at 5.0: held until 6.0
    assert p.hold("qc1", 5.99).cause is HoldCause.PREDICTED_REACH
    assert p.hold("qc1", 6.0) is None
    assert p.next_end(5.5) == pytest.approx(6.0)


def test_a_changed_decision_keeps_the_old_area_for_the_resume_time():
    p = policy()
    predict(p, 1.0, "QC1")
    predict(p, 1.2, "QC2")
    assert p.hold("qc2", 1.3).cause is HoldCause.PREDICTED_REACH
    assert p.hold("qc1", 2.1).text == "predicted reach to QC1"  # until 2.2
    assert p.hold("qc1", 2.2) is None


def test_the_hand_in_an_area_holds_it_while_inside_and_after_leaving():
    p = policy()
    area(p, 1.0, "QC1")
    assert p.hold("qc1", 3.0) == Hold(HoldCause.HAND_IN_AREA, "hand in QC1", "QC1")
    area(p, 3.0, None)
    assert p.hold("qc1", 3.5) == Hold(HoldCause.HAND_LEFT, "hand left QC1", "QC1")
    assert p.hold("qc1", 4.0) is None


def test_entering_an_area_does_not_end_a_decision_by_itself():
    # Only the tracker ends a reach's decision (it withdraws it on entry): the policy
    # keeps a decision until a prediction event replaces it.
    p = policy()
    predict(p, 1.0, "QC1")
    area(p, 1.5, "QC2")
    assert p.hold("qc1", 10.0).cause is HoldCause.PREDICTED_REACH


def test_lost_perception_holds_every_joint_state_until_data_and_the_resume_time_are_back():
    p = policy()
    hand(p, 1.0)
    assert p.perception_deadline() == pytest.approx(1.5)
    assert not p.check_perception(1.4)
    assert p.check_perception(1.5)
    lost = p.hold("home", 1.6)  # even a joint state that reaches into no area
    assert lost is not None and lost.cause is HoldCause.PERCEPTION_LOST
    assert lost.cause.is_perception
    assert hand(p, 2.0)  # data back: the holds changed
    back = p.hold("home", 2.5)
    assert back is not None and back.cause is HoldCause.PERCEPTION_RESUMING
    assert p.hold("home", 3.0) is None
    assert p.next_end(2.5) == pytest.approx(3.0)


def test_a_lost_sample_does_not_move_the_perception_deadline():
    p = policy()
    hand(p, 1.0)
    assert not hand(p, 1.2, position=None)
    assert p.perception_deadline() == pytest.approx(1.5)


def test_operator_causes_are_not_perception_causes():
    operator = {HoldCause.HAND_IN_AREA, HoldCause.HAND_LEFT, HoldCause.PREDICTED_REACH}
    guard = {HoldCause.SEPARATION}  # the distance guard's, not the operator's
    assert {c for c in HoldCause if not c.is_perception} == operator | guard


def likely(p: HoldPolicy, t: float, target: str | None, probs: dict[str, float]) -> bool:
    return p.observe(
        PredictionEvent(t=t, origin="N", target=target, scores={}, probabilities=probs), t
    )


def test_pause_probability_holds_an_area_at_the_threshold_without_it_being_named():
    p = HoldPolicy(MAP, resume_after_s=1.0, hand_lost_s=0.5, now=0.0, pause_probability=0.3)
    likely(p, 1.0, None, {"QC1": 0.35, "QC2": 0.65})  # undecided, yet QC1 may be next
    assert p.hold("qc1", 1.5) == Hold(HoldCause.PREDICTED_REACH, "predicted reach to QC1", "QC1")
    assert p.hold("qc2", 1.5).cause is HoldCause.PREDICTED_REACH
    assert set(p.held_areas(1.5)) == {"QC1", "QC2"}
    likely(p, 2.0, "QC2", {"QC1": 0.05, "QC2": 0.95})  # QC1 fell below: resume time
    assert p.hold("qc1", 2.99).cause is HoldCause.PREDICTED_REACH
    assert p.hold("qc1", 3.0) is None
    assert p.hold("qc2", 3.5).cause is HoldCause.PREDICTED_REACH  # named, standing


def test_an_area_held_at_pause_probability_carries_when_the_hand_arrives():
    """A robot deciding between a retreat and a pause needs the arrival of every held
    area's hand (reachflow/conflicts.py), not only the named target's."""
    p = HoldPolicy(MAP, resume_after_s=1.0, hand_lost_s=0.5, now=0.0, pause_probability=0.3)
    p.observe(
        PredictionEvent(
            t=1.0, origin="N", target="QC2", scores={}, eta_s=0.8,
            probabilities={"QC1": 0.35, "QC2": 0.65}, etas={"QC1": 0.4, "QC2": 0.8},
        ),
        1.0,
    )
    assert p.hold("qc2", 1.2).arrives_at == pytest.approx(1.8)  # the target, by eta_s
    assert p.hold("qc1", 1.2).arrives_at == pytest.approx(1.4)
    p.observe(
        PredictionEvent(
            t=1.1, origin="N", target="QC2", scores={}, eta_s=0.7,
            probabilities={"QC1": 0.35, "QC2": 0.65}, etas={"QC1": None, "QC2": 0.7},
        ),
        1.1,
    )
    assert p.hold("qc1", 1.2).arrives_at is None  # no longer closing in: unknown


def test_without_pause_probability_only_the_named_target_holds():
    p = policy()
    likely(p, 1.0, None, {"QC1": 0.45, "QC2": 0.55})
    assert p.hold("qc1", 1.5) is None and p.hold("qc2", 1.5) is None
