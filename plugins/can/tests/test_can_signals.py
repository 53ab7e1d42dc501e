"""Which robot state changes send an event frame, and what the state bytes say."""

from __future__ import annotations

from pathlib import Path

import pytest
from can_testing import bench_workcell
from reachflow_can.frames import UNKNOWN_STATE, EventKind, Flag
from reachflow_can.options import CanSettings, signal_codes
from reachflow_can.signals import SignalState, event_for


@pytest.mark.parametrize(
    ("previous", "new", "kind"),
    [
        ("moving", "stopping", EventKind.PAUSE),
        ("moving", "paused", EventKind.PAUSE),  # a backend that stops at once
        ("idle", "paused", EventKind.PAUSE),
        ("stopping", "paused", EventKind.STANDSTILL),
        ("paused", "moving", EventKind.RESUME),
        ("stopping", "moving", EventKind.RESUME),
        ("waiting", "moving", EventKind.RESUME),
        ("lost", "moving", EventKind.RESUME),
        ("idle", "waiting", EventKind.WAIT),
        ("moving", "lost", EventKind.LOST),
        (None, "lost", EventKind.LOST),
        ("waiting", "idle", EventKind.RELEASE),
        ("lost", "idle", EventKind.RELEASE),
        ("moving", "dancing", EventKind.PAUSE),  # unknown state: never "all clear"
        ("idle", "moving", None),  # a normal start is no event
        ("moving", "idle", None),  # nor a finished motion
        (None, "idle", None),
        ("paused", "paused", None),  # a new reason alone
    ],
)
def test_event_for_every_state_change(previous: str | None, new: str, kind: EventKind) -> None:
    assert event_for(previous, new) == kind


def _signals(tmp_path: Path) -> SignalState:
    workcell = bench_workcell(tmp_path)
    return SignalState(signal_codes(CanSettings(channel="x"), workcell))


def test_before_any_robot_event_the_state_is_unknown_and_held(tmp_path: Path) -> None:
    values = _signals(tmp_path).values()
    assert values["state"] == UNKNOWN_STATE
    assert values["flags"] == Flag.RUNNING | Flag.ACTING | Flag.HELD
    assert values["area"] == values["target"] == values["hand"] == 0


def test_values_follow_robot_prediction_and_area_events(tmp_path: Path) -> None:
    signals = _signals(tmp_path)
    assert signals.observe({"type": "robot", "state": "moving", "target": "q2"}) is None
    signals.observe({"type": "prediction", "origin": "N", "target": "Q2", "scores": {}})
    signals.observe({"type": "area", "area": "Q1"})
    values = signals.values()
    assert values["state"] == 1  # moving
    assert values["target"] == 3  # q2 is the third joint state
    assert values["target_area"] == 3  # q2 reaches into Q2, the third area
    assert values["area"] == 3  # Q2 predicted
    assert values["hand"] == 2  # hand in Q1
    # Q2 predicted and the robot heading into Q2: a conflict; Q1 is critical.
    assert values["flags"] == Flag.RUNNING | Flag.ACTING | Flag.CONFLICT | Flag.HAND_IN_CRITICAL


def test_a_prediction_elsewhere_is_no_conflict_and_a_pause_is_held(tmp_path: Path) -> None:
    signals = _signals(tmp_path)
    signals.observe({"type": "robot", "state": "moving", "target": "q1"})
    signals.observe({"type": "prediction", "origin": "N", "target": "Q2", "scores": {}})
    assert not signals.flags() & Flag.CONFLICT
    assert signals.observe({"type": "robot", "state": "stopping", "target": "q1"}) == (
        EventKind.PAUSE
    )
    assert signals.flags() & Flag.HELD
    signals.observe({"type": "prediction", "origin": "N", "target": None, "scores": {}})
    assert signals.values()["area"] == 0


def test_event_counter_counts_events_and_rolls_over(tmp_path: Path) -> None:
    signals = _signals(tmp_path)
    assert signals.count_event(EventKind.PAUSE) == 1
    assert signals.values()["event"] == EventKind.PAUSE
    signals.event_counter = 255
    assert signals.count_event(EventKind.RESUME) == 0
    assert signals.values()["event_counter"] == 0
