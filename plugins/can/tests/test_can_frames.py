"""Frame layouts and checksums, byte by byte, against the README's table."""

from __future__ import annotations

import pytest
from reachflow_can.frames import (
    DEFAULT_EVENT_LAYOUT,
    DEFAULT_STATE_LAYOUT,
    Layout,
    crc8_sae_j1850,
    layout_problem,
    sum8,
    xor8,
)


def test_crc8_matches_the_sae_j1850_catalogue_check_value() -> None:
    # The CRC catalogue's check value for CRC-8/SAE-J1850 over the ASCII digits 1..9.
    assert crc8_sae_j1850(b"123456789") == 0x4B
    # No data: init 0xFF, final XOR 0xFF.
    assert crc8_sae_j1850(b"") == 0x00


def test_xor_and_sum_checksums() -> None:
    assert xor8([0x01, 0x02, 0x03]) == 0x00
    assert xor8([0xF0, 0x0F]) == 0xFF
    assert sum8([0x01, 0x02, 0x03]) == 0x06
    assert sum8([0xFF, 0x02]) == 0x01  # modulo 256


def test_default_layouts_are_the_documented_eight_bytes() -> None:
    assert DEFAULT_STATE_LAYOUT == (
        "state", "area", "target", "flags", "event", "event_counter", "counter", "checksum"
    )
    assert DEFAULT_EVENT_LAYOUT == (
        "event", "area", "target", "state", "flags", "counter", "copy", "checksum"
    )


def test_state_frame_bytes_sit_where_the_layout_says_with_a_crc_over_the_rest() -> None:
    layout = Layout(DEFAULT_STATE_LAYOUT)
    data = layout.encode(
        {"state": 3, "area": 2, "target": 5, "flags": 0x0B, "event": 1, "event_counter": 7,
         "counter": 200, "hand": 9}  # hand is not in this layout: ignored
    )
    assert len(data) == 8
    assert list(data[:7]) == [3, 2, 5, 0x0B, 1, 7, 200]
    assert data[7] == crc8_sae_j1850(bytes([3, 2, 5, 0x0B, 1, 7, 200]))


def test_missing_values_are_zero_and_zero_fields_pad() -> None:
    layout = Layout(("state", "zero", "zero", "area"), checksum="xor")
    assert layout.encode({"state": 4}) == bytes([4, 0, 0, 0])


def test_checksum_may_sit_anywhere_and_covers_the_other_bytes() -> None:
    layout = Layout(("checksum", "state", "area"), checksum="sum")
    data = layout.encode({"state": 0xF0, "area": 0x20})
    assert data == bytes([(0xF0 + 0x20) & 0xFF, 0xF0, 0x20])
    assert layout.decode(data) == {"checksum": 0x10, "state": 0xF0, "area": 0x20}


def test_decode_refuses_corrupted_short_and_all_zero_frames() -> None:
    layout = Layout(DEFAULT_STATE_LAYOUT)
    good = layout.encode({"state": 1, "counter": 9})
    assert layout.decode(good) is not None
    for bit in range(64):  # every single-bit error is caught by a CRC-8
        corrupted = bytearray(good)
        corrupted[bit // 8] ^= 1 << (bit % 8)
        assert layout.decode(corrupted) is None, bit
    assert layout.decode(good[:7]) is None
    assert layout.decode(bytes(8)) is None  # a zeroed buffer never reads as "idle"


@pytest.mark.parametrize(
    ("fields", "fragment"),
    [
        ((), "1 to 8"),
        (("state", "area", "target", "flags", "event", "hand", "copy", "counter", "checksum"),
         "9 fields"),
        (("state", "speed"), "unknown field 'speed'"),
        (("state", "area", "area"), "names 'area' twice"),
        (("area", "checksum"), "no 'state' field"),
    ],
)
def test_layout_problems_are_named(fields: tuple[str, ...], fragment: str) -> None:
    problem = layout_problem(fields, needs="state")
    assert problem is not None and fragment in problem


def test_zero_padding_may_repeat() -> None:
    assert layout_problem(("state", "zero", "zero"), needs="state") is None
