"""The streaming approximate-time matcher: which colour pairs with which depth, and when."""

from __future__ import annotations

import pytest
from reachflow_replay.pairing import ApproximateTimePairer


def pairs_of(pairer: ApproximateTimePairer, events: list[tuple[str, float]]) -> list[tuple]:
    """Feed ("c" | "d", t) events in order; (colour t, depth t) of every pair, in order."""
    out = []
    for kind, t in events:
        push = pairer.push_color if kind == "c" else pairer.push_depth
        out += [(p.t, p.depth_t) for p in push(t, f"{kind}{t}")]
    out += [(p.t, p.depth_t) for p in pairer.finish()]
    return out


def counts(pairer: ApproximateTimePairer) -> tuple[int, int, int]:
    return pairer.paired, pairer.color_dropped, pairer.depth_dropped


def test_each_colour_takes_the_nearest_depth_within_slop() -> None:
    pairer = ApproximateTimePairer(0.02)
    # Colour at 1.00 has depths at 0.99 (10 ms away) and 1.005 (5 ms): the nearer wins,
    # and 0.99, older than the depth used, can never pair: dropped.
    got = pairs_of(pairer, [("d", 0.99), ("c", 1.0), ("d", 1.005), ("d", 1.04)])
    assert got == [(1.0, 1.005)]
    assert counts(pairer) == (1, 0, 2)  # 0.99 skipped over, 1.04 left at the end


def test_nothing_within_slop_drops_the_colour() -> None:
    pairer = ApproximateTimePairer(0.01)
    assert pairs_of(pairer, [("c", 1.0), ("d", 1.015)]) == []
    assert counts(pairer) == (0, 1, 1)


def test_a_colour_waits_until_no_nearer_depth_can_come() -> None:
    pairer = ApproximateTimePairer(0.02)
    assert pairer.push_color(1.0, "c") == []
    assert pairer.push_depth(1.01, "d1") == []  # 1.01 is not past 1.0 + slop: wait
    assert pairer.push_depth(1.015, "d2") == []
    (pair,) = pairer.push_depth(1.03, "d3")  # past the slop: decide now
    assert (pair.color, pair.depth, pair.depth_t) == ("c", "d1", 1.01)


def test_depth_may_arrive_before_or_after_its_colour() -> None:
    # Depth received late (the bag is in receive order) still pairs by stamp.
    pairer = ApproximateTimePairer(0.02)
    events = [("c", 0.0), ("c", 0.033), ("d", 0.005), ("c", 0.067), ("d", 0.038), ("d", 0.072)]
    got = pairs_of(pairer, events)
    assert got == [(0.0, 0.005), (0.033, 0.038), (0.067, 0.072)]
    assert counts(pairer) == (3, 0, 0)


def test_a_depth_is_used_once_and_order_is_kept() -> None:
    # Two colours 10 ms apart share one depth between them: the first colour takes it, the
    # second has nothing left within slop.
    pairer = ApproximateTimePairer(0.02)
    got = pairs_of(pairer, [("c", 1.0), ("c", 1.01), ("d", 1.006), ("d", 1.1)])
    assert got == [(1.0, 1.006)]
    assert counts(pairer) == (1, 1, 1)


def test_out_of_order_colour_is_dropped() -> None:
    pairer = ApproximateTimePairer(0.02)
    got = pairs_of(pairer, [("c", 1.0), ("d", 1.0), ("d", 1.1), ("c", 0.5), ("c", 1.0)])
    assert got == [(1.0, 1.0)]
    assert counts(pairer) == (1, 2, 1)


def test_a_colour_arriving_late_but_before_its_decision_takes_its_place() -> None:
    pairer = ApproximateTimePairer(0.02)
    events = [("c", 0.0), ("c", 0.066), ("c", 0.033), ("d", 0.0), ("d", 0.033), ("d", 0.066)]
    assert pairs_of(pairer, events) == [(0.0, 0.0), (0.033, 0.033), (0.066, 0.066)]


def test_thirty_hertz_with_jitter_pairs_the_frames_inside_slop() -> None:
    # Colour at k/30 s; depth 5 ms later, but 15 ms later for every fifth frame (k % 5 == 2):
    # 15 ms > slop of 10 ms from its own colour, and 33.3 - 15 = 18.3 ms > 10 ms from the
    # next one, so those 6 colours and 6 depths cannot pair. 30 - 6 = 24 pairs.
    period = 1 / 30
    pairer = ApproximateTimePairer(0.01)
    events = []
    for k in range(30):
        events.append(("c", k * period))
        events.append(("d", k * period + (0.015 if k % 5 == 2 else 0.005)))
    got = pairs_of(pairer, events)
    assert len(got) == 24
    assert counts(pairer) == (24, 6, 6)
    assert all(abs(d - c - 0.005) < 1e-9 for c, d in got)


def test_max_pending_bounds_colours_waiting_for_a_silent_depth_stream() -> None:
    pairer = ApproximateTimePairer(0.02, max_pending=3)
    decided = []
    for k in range(5):
        decided += pairer.push_color(k * 0.1, k)
    # Five colours, room for three: the two oldest were decided (nothing to pair: dropped).
    assert decided == []
    assert counts(pairer) == (0, 2, 0)
    assert pairer.colors_seen == 5


def test_negative_slop_is_refused() -> None:
    with pytest.raises(ValueError, match="slop_s"):
        ApproximateTimePairer(-0.01)
