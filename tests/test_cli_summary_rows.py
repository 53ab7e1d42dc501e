"""The printed summary: one row per figure, each under the label that says what it is."""

from __future__ import annotations

from collections import Counter

from reachflow.cli import SUMMARY_ROWS, format_summary


def test_every_figure_is_printed_once() -> None:
    # A key listed twice printed one figure under two labels ("slowed by the distance
    # guard" and "slowed for a reach" for the same time below full speed).
    twice = [key for key, n in Counter(key for key, _ in SUMMARY_ROWS).items() if n > 1]
    assert twice == []


def printed_rows(summary: dict) -> list[list[str]]:
    """The printed summary's rows below its heading, as [label, value]."""
    rows = [line.rsplit(maxsplit=1) for line in format_summary(summary).splitlines()[1:]]
    return [[label.strip(), value] for label, value in rows]


def test_time_below_full_speed_is_not_blamed_on_a_guard_that_is_not_there() -> None:
    assert printed_rows({"method": "fused", "slowed_s": 5.18, "slowdowns": 3}) == [
        ["robot below full speed, any reason (s)", "5.18"],
        ["robot slowed for a predicted reach", "3"],
    ]


def test_samples_dropped_as_jumps_are_printed_beside_the_lost_ones() -> None:
    assert printed_rows({"method": "fused", "lost_samples": 3, "jumped_samples": 12}) == [
        ["samples without a hand", "3"],
        ["samples dropped off the hand's track", "12"],
    ]
