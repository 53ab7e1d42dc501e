"""The pure part of the plot: which events are kept, and the bands they make."""

from __future__ import annotations

import pytest
from reachflow_plot.timeline import (
    Band,
    Contact,
    Demonstration,
    Timeline,
    clip,
    panel_windows,
    robot_bands,
    step_bands,
    summary_line,
)


def test_area_bands_hold_from_entering_to_leaving_and_none_draws_nothing() -> None:
    changes = [(0.0, "N"), (1.5, None), (2.0, "Q2"), (3.9, None), (4.4, "N")]
    assert step_bands(changes, end_t=6.0) == [
        Band(0.0, 1.5, "N"),
        Band(2.0, 3.9, "Q2"),
        Band(4.4, 6.0, "N"),  # still inside at the end: holds until the run ends
    ]


def test_repeats_merge_empty_bands_vanish_and_the_later_of_two_same_time_changes_wins() -> None:
    changes = [(0.0, "N"), (1.0, "Q1"), (1.0, "Q2"), (2.0, "Q2"), (3.0, None)]
    # Q1 lasts no time at all; Q2 from 1.0 and again from 2.0 is one band 1.0-3.0.
    assert step_bands(changes, end_t=5.0) == [Band(0.0, 1.0, "N"), Band(1.0, 3.0, "Q2")]


def test_changes_after_the_end_are_ignored_and_the_last_band_is_cut_at_the_end() -> None:
    changes = [(4.0, "Q1"), (0.0, "N"), (7.0, "Q2")]  # out of order: sorted by time
    assert step_bands(changes, end_t=6.0) == [Band(0.0, 4.0, "N"), Band(4.0, 6.0, "Q1")]
    assert step_bands([], end_t=6.0) == []


def test_robot_bands_split_by_state_and_by_target() -> None:
    changes = [
        (0.0, "idle", None),
        (0.0, "moving", "q1"),  # idle for no time at all: no band
        (0.68, "idle", None),
        (0.68, "moving", "home"),
        (1.36, "moving", "q2"),  # same state, new target: a new state band
        (2.0, "stopping", "q2"),
        (2.1, "paused", "q2"),
        (3.0, "moving", "q2"),
    ]
    states, targets = robot_bands(changes, end_t=4.0)
    assert states == [
        Band(0.0, 0.68, "moving", "q1"),
        Band(0.68, 1.36, "moving", "home"),
        Band(1.36, 2.0, "moving", "q2"),
        Band(2.0, 2.1, "stopping", "q2"),
        Band(2.1, 3.0, "paused", "q2"),
        Band(3.0, 4.0, "moving", "q2"),
    ]
    # The target row does not care about the state: q2 from 1.36 to the end, unbroken.
    assert targets == [Band(0.0, 0.68, "q1"), Band(0.68, 1.36, "home"), Band(1.36, 4.0, "q2")]


def test_a_lost_robot_with_no_target_still_shows_its_state() -> None:
    states, targets = robot_bands([(0.0, "moving", "q1"), (1.0, "lost", None)], end_t=2.0)
    assert states == [Band(0.0, 1.0, "moving", "q1"), Band(1.0, 2.0, "lost", None)]
    assert targets == [Band(0.0, 1.0, "q1")]


def _events() -> list[dict]:
    """A short run as the event bus publishes it (fields as in events.schema.json)."""
    hand = [{"t": i * 0.1, "type": "hand", "position": [0.3, 0.0, 0.8], "confidence": 1.0}
            for i in range(100)]
    return [
        hand[0],
        {"t": 0.0, "type": "robot", "state": "moving", "target": "q1", "reason": "cycle"},
        {"t": 0.0, "type": "area", "area": "N", "left": None, "left_t": None},
        *hand[1:61],  # up to t=6.0
        {"t": 6.03, "type": "area", "area": None, "left": "N", "left_t": 5.41},
        {"t": 6.03, "type": "prediction", "origin": "N", "target": "Q1", "scores": {"Q1": 1.0}},
        {"t": 6.05, "type": "robot", "state": "stopping", "target": "q1", "reason": "predicted"},
        {"t": 6.07, "type": "robot", "state": "stopping", "target": "q1", "reason": "again"},
        {"t": 6.09, "type": "robot", "state": "paused", "target": "q1", "reason": "predicted"},
        {"t": 6.12, "type": "area", "area": "Q1", "left": None, "left_t": None},
        {"t": 6.12, "type": "prediction", "origin": "N", "target": None, "scores": {}},
        {"t": 6.12, "type": "motion", "origin": "N", "target": "Q1", "learnt": True},
        {"t": 6.5, "type": "contact", "distance_m": 0.04, "link": "wrist_3"},
        {"t": 6.6, "type": "warning", "message": "something"},
        *hand[67:],  # from t=6.7
        {"t": 9.95, "type": "motion", "origin": "Q1", "target": "N", "learnt": False},
        {"t": 10.0, "type": "summary", "reaches": 2, "predictions": 1, "stops": 1},
    ]


def test_the_timeline_keeps_only_what_it_draws() -> None:
    timeline = Timeline().extend(_events())
    assert timeline.events == 94 + 14  # hand samples are counted, not kept
    assert (timeline.first_t, timeline.last_t, timeline.end_t) == (0.0, 10.0, 10.0)
    assert timeline.areas == [(0.0, "N"), (6.03, None), (6.12, "Q1")]
    assert timeline.predictions == [(6.03, "Q1"), (6.12, None)]
    # The second "stopping" only changed the reason: nothing to draw, not kept.
    assert timeline.robot == [(0.0, "moving", "q1"), (6.05, "stopping", "q1"),
                              (6.09, "paused", "q1")]
    assert timeline.contacts == [Contact(6.5, 0.04, "wrist_3")]
    assert timeline.demonstrations == [Demonstration(6.12, "N", "Q1")]  # learnt only
    assert timeline.summary is not None and timeline.summary["stops"] == 1


def test_bands_of_a_collected_run() -> None:
    timeline = Timeline().extend(_events())
    end = timeline.end_t
    assert end == 10.0
    assert step_bands(timeline.areas, end) == [Band(0.0, 6.03, "N"), Band(6.12, 10.0, "Q1")]
    # The prediction named Q1 from 6.03 until it was withdrawn when the hand arrived.
    assert step_bands(timeline.predictions, end) == [Band(6.03, 6.12, "Q1")]
    states, _ = robot_bands(timeline.robot, end)
    assert [(b.label, b.start, b.end) for b in states] == [
        ("moving", 0.0, 6.05), ("stopping", 6.05, 6.09), ("paused", 6.09, 10.0)
    ]


def test_without_a_summary_the_tracks_end_at_the_last_event() -> None:
    timeline = Timeline().extend(_events()[:-1])
    assert timeline.summary is None
    assert timeline.end_t == 9.95


def test_panels_cover_the_run_in_whole_widths() -> None:
    assert panel_windows(0.0, 25.0, 10.0) == [(0.0, 10.0), (10.0, 20.0), (20.0, 30.0)]
    assert panel_windows(0.0, 20.0, 10.0) == [(0.0, 10.0), (10.0, 20.0)]
    assert panel_windows(3.0, 5.0, None) == [(3.0, 5.0)]
    assert panel_windows(0.0, 5.0, 10.0) == [(0.0, 10.0)]  # a short run: one whole panel


def test_clip_keeps_the_part_inside_a_panel() -> None:
    bands = [Band(2.0, 4.0, "N"), Band(8.0, 12.0, "Q1", "x"), Band(20.0, 21.0, "Q2")]
    assert clip(bands, 10.0, 20.0) == [Band(10.0, 12.0, "Q1", "x")]


def test_summary_line_gives_the_key_figures() -> None:
    line = summary_line({
        "t": 29.0, "type": "summary", "critical_reaches": 5, "in_time": 4, "wrong": 1,
        "false_stops": 2, "stray_stops": 1, "stops": 3, "paused_s": 6.424, "reaches": 14,
        "ended_by": "data ended",
    })
    for part in ("in time 4/5 (80 %)", "wrong 1/5 (20 %)", "false stops 2", "stray stops 1",
                 "stops 3", "paused 6.4 s", "reaches 14", "ended: data ended"):
        assert part in line
    assert "no-predict" not in line
    assert "no-predict" in summary_line({"stops": 0, "predict": False})


@pytest.mark.parametrize("end_t, at", [(12.345, "run at t=12.35 s;"), (None, "run;")])
def test_summary_line_says_a_run_without_summary_is_incomplete(end_t, at) -> None:
    line = summary_line(None, end_t)
    assert line.startswith("INCOMPLETE")
    assert at in line
