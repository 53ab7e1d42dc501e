"""The summary's hold-time split: justified, unjustified, perception."""

from __future__ import annotations

from reachflow.hold_ledger import HoldLedger
from reachflow.holds import Hold, HoldCause


def test_the_ledger_splits_hold_time_by_whether_the_hand_came():
    ledger = HoldLedger(resume_after_s=1.0)
    wrong = Hold(HoldCause.PREDICTED_REACH, "predicted reach to QC1_in", "QC1_in")
    right = Hold(HoldCause.PREDICTED_REACH, "predicted reach to QC2_in", "QC2_in")
    just_left = Hold(HoldCause.HAND_LEFT, "hand left QC2_in", "QC2_in")
    ledger.holding(wrong, 0.0)      # 0-2 s for QC1_in: the hand never goes there
    ledger.holding(None, 2.0)
    ledger.holding(right, 3.0)      # 3-4 s for QC2_in: the hand arrives 0.5 s after
    ledger.holding(None, 4.0)
    ledger.hand_in("QC2_in", 4.5)
    ledger.hand_in(None, 5.0)
    ledger.holding(just_left, 5.5)  # 5.5-6 s: began 0.5 s after the hand left
    ledger.holding(None, 6.0)
    lost = Hold(HoldCause.PERCEPTION_LOST, "perception lost")
    ledger.holding(lost, 7.0)
    figures = ledger.figures(now=7.25)  # still held: counted up to now
    assert figures["held_unjustified_s"] == 2.0
    assert figures["held_justified_s"] == 1.5
    assert figures["held_perception_s"] == 0.25
