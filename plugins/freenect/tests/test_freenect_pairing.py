"""Pairing colour and depth frames by device timestamps."""

from __future__ import annotations

from reachflow_freenect.pairing import FramePairer, Pair, Stamped, tick_difference


def feed(pairer: FramePairer, frames: list[tuple[str, int, str]]) -> list[tuple[str, str]]:
    """Feed (stream, timestamp, label) in order; the labels of the pairs made."""
    pairs: list[tuple[str, str]] = []
    for stream, timestamp, label in frames:
        pair = pairer.add(stream, Stamped(label, timestamp, 0.0))
        if isinstance(pair, Pair):
            pairs.append((pair.rgb.image, pair.depth.image))
    return pairs


def interleaved(count: int, period: int, rgb_offset: int, start: int = 0) -> list:
    frames = []
    for i in range(count):
        frames.append(("depth", start + i * period, f"d{i}"))
        frames.append(("rgb", start + i * period + rgb_offset, f"r{i}"))
    return frames


def test_tick_difference_wraps_at_32_bits() -> None:
    assert tick_difference(5, 2**32 - 5) == 10
    assert tick_difference(2**32 - 5, 5) == -10
    assert tick_difference(100, 40) == 60


def test_pairs_each_colour_frame_with_the_depth_frame_of_its_moment() -> None:
    pairs = feed(FramePairer(), interleaved(6, 1000, 300))
    # frame 0 goes while the period is unknown; 1..5 pair with their own partner
    assert pairs == [(f"r{i}", f"d{i}") for i in range(1, 6)]


def test_any_tick_rate_works_because_the_period_is_learnt() -> None:
    for period in (33, 2_000_000):
        pairs = feed(FramePairer(), interleaved(5, period, period // 3))
        assert pairs == [(f"r{i}", f"d{i}") for i in range(1, 5)]


def test_a_lost_colour_frame_drops_its_depth_instead_of_mispairing_it() -> None:
    frames = [f for f in interleaved(8, 1000, 300) if f[2] != "r4"]
    pairer = FramePairer()
    pairs = feed(pairer, frames)
    assert ("r5", "d4") not in pairs
    assert pairs == [(f"r{i}", f"d{i}") for i in (1, 2, 3, 5, 6, 7)]
    assert pairer.unpaired == 3  # d0 and r0 while learning, d4


def test_colour_arriving_first_pairs_too() -> None:
    frames = []
    for i in range(5):
        frames.append(("rgb", i * 1000 + 400, f"r{i}"))
        frames.append(("depth", i * 1000, f"d{i}"))
    assert feed(FramePairer(), frames)[-3:] == [("r2", "d2"), ("r3", "d3"), ("r4", "d4")]


def test_timestamps_that_wrap_around_still_pair() -> None:
    start = 2**32 - 2500
    pairs = feed(FramePairer(), [(s, t % 2**32, n) for s, t, n in interleaved(6, 1000, 300, start)])
    assert pairs == [(f"r{i}", f"d{i}") for i in range(1, 6)]


def test_reset_forgets_pending_frames_and_the_period() -> None:
    pairer = FramePairer()
    feed(pairer, [*interleaved(3, 1000, 300), ("depth", 3000, "d3")])
    pairer.reset()
    assert pairer.tolerance() is None
    # after a reopen the device's clock may start again from anything
    assert feed(pairer, interleaved(3, 1000, 300, start=10)) == [("r1", "d1"), ("r2", "d2")]
