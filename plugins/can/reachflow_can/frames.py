"""The bytes on the wire: codes, frame layouts and checksums.

Pure Python, no python-can: a receiver written in Python (or a test) can import this
module to decode frames, and everything here is easy to reason about byte by byte.

A frame's payload is a *layout*: a list of one-byte fields, in order (its length is the
frame's DLC, 1 to 8). The ``checksum`` field, when present, is computed over every other
byte of the frame in order, so a receiver can reject a corrupted or zeroed frame. The
codes are part of the user-facing contract documented in ``plugins/can/README.md``:
extend them, never renumber them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from enum import IntEnum, IntFlag

STATE_CODES: dict[str, int] = {
    "idle": 0,
    "moving": 1,
    "stopping": 2,
    "paused": 3,
    "waiting": 4,
    "lost": 5,
}
"""Robot state (a ``robot`` event's ``state``) to its byte."""

UNKNOWN_STATE = 0xFF
"""No robot state yet (before the first ``robot`` event, or a workcell without a robot),
or a state this version does not know: a receiver should treat it as "stop"."""

NO_CODE = 0
"""Area or joint-state byte meaning "none"."""


class EventKind(IntEnum):
    """What an event frame announces (the ``event`` byte)."""

    NONE = 0
    """Only in state frames: no event frame was sent yet."""
    PAUSE = 1
    """The robot was told to stop (it entered ``stopping``, or ``paused`` directly)."""
    RESUME = 2
    """A hold ended and the robot moves again (``stopping``/``paused``/``waiting``/``lost``
    to ``moving``)."""
    LOST = 3
    """The robot backend lost its link (state ``lost``; it never resumes by itself)."""
    WAIT = 4
    """A motion is held before it starts (state ``waiting``)."""
    STANDSTILL = 5
    """A pausing robot came to rest (``stopping`` to ``paused``)."""
    END = 6
    """The run ended (data ended, Ctrl-C or an error); the cyclic frames stop next."""
    RELEASE = 7
    """A hold ended with the robot idle (its held motion was dropped, or the link came
    back with the robot standing)."""


class Flag(IntFlag):
    """Bits of the ``flags`` byte."""

    RUNNING = 0x01
    """The run is in progress; clear in the last frames of a run."""
    ACTING = 0x02
    """Predictions may pause the robot; clear in a ``--no-predict`` run."""
    CONFLICT = 0x04
    """The predicted area is the area the robot's current target reaches into."""
    HELD = 0x08
    """The robot state is ``stopping``, ``paused``, ``waiting`` or ``lost`` (or unknown)."""
    HAND_IN_CRITICAL = 0x10
    """The hand is inside a critical area."""


FIELDS: tuple[str, ...] = (
    "state",
    "area",
    "target",
    "target_area",
    "hand",
    "flags",
    "event",
    "event_counter",
    "counter",
    "copy",
    "checksum",
    "zero",
)
"""Every field a layout may name; each is one byte (see the README's table)."""

REPEATABLE_FIELDS = frozenset({"zero"})
"""Fields that may appear more than once in a layout (padding)."""

DEFAULT_STATE_LAYOUT: tuple[str, ...] = (
    "state",
    "area",
    "target",
    "flags",
    "event",
    "event_counter",
    "counter",
    "checksum",
)
DEFAULT_EVENT_LAYOUT: tuple[str, ...] = (
    "event",
    "area",
    "target",
    "state",
    "flags",
    "counter",
    "copy",
    "checksum",
)
MAX_DLC = 8
"""Classic CAN: at most eight data bytes."""


# --------------------------------------------------------------------------- checksums


def _crc8_table(poly: int) -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ poly) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_CRC8_SAE_J1850 = _crc8_table(0x1D)


def crc8_sae_j1850(data: Iterable[int]) -> int:
    """CRC-8 SAE J1850 (poly 0x1D, init 0xFF, final XOR 0xFF), as AUTOSAR's E2E profiles.

    The catalogue check value: ``crc8_sae_j1850(b"123456789") == 0x4B``.
    """
    crc = 0xFF
    for byte in data:
        crc = _CRC8_SAE_J1850[crc ^ byte]
    return crc ^ 0xFF


def xor8(data: Iterable[int]) -> int:
    """XOR of the bytes (cheap for a PLC; misses two equal flips in one bit column)."""
    result = 0
    for byte in data:
        result ^= byte
    return result


def sum8(data: Iterable[int]) -> int:
    """Sum of the bytes modulo 256."""
    return sum(data) & 0xFF


CHECKSUMS: dict[str, Callable[[Iterable[int]], int]] = {
    "crc8": crc8_sae_j1850,
    "xor": xor8,
    "sum": sum8,
}
"""Checksum algorithms by their option name."""


# --------------------------------------------------------------------------- layouts


def layout_problem(fields: Sequence[str], *, needs: str) -> str | None:
    """Why ``fields`` is not a usable layout (None when it is).

    :param needs: the field the frame is useless without (``state`` or ``event``).
    """
    if not 1 <= len(fields) <= MAX_DLC:
        return f"has {len(fields)} fields; a classic CAN frame holds 1 to {MAX_DLC} bytes"
    unknown = [f for f in fields if f not in FIELDS]
    if unknown:
        return f"has unknown field {unknown[0]!r}; fields are {', '.join(FIELDS)}"
    seen: set[str] = set()
    for name in fields:
        if name in seen and name not in REPEATABLE_FIELDS:
            return f"names {name!r} twice; only 'zero' (padding) may repeat"
        seen.add(name)
    if needs not in seen:
        return f"has no {needs!r} field; a receiver needs it"
    return None


@dataclass(frozen=True)
class Layout:
    """One frame's payload layout and its checksum algorithm."""

    fields: tuple[str, ...]
    checksum: str = "crc8"

    @property
    def dlc(self) -> int:
        return len(self.fields)

    def encode(self, values: Mapping[str, int]) -> bytes:
        """The payload for ``values`` (field name to 0-255; absent fields are 0)."""
        data = bytearray(0 if name in ("checksum", "zero") else values.get(name, 0)
                         for name in self.fields)
        if "checksum" in self.fields:
            position = self.fields.index("checksum")
            data[position] = self._checksum_of(data, position)
        return bytes(data)

    def decode(self, data: bytes | bytearray | Sequence[int]) -> dict[str, int] | None:
        """Field values of a received payload, or None when its length or checksum is wrong."""
        payload = bytes(data)
        if len(payload) != self.dlc:
            return None
        if "checksum" in self.fields:
            position = self.fields.index("checksum")
            if payload[position] != self._checksum_of(payload, position):
                return None
        return {name: payload[i] for i, name in enumerate(self.fields) if name != "zero"}

    def _checksum_of(self, data: bytes | bytearray, position: int) -> int:
        return CHECKSUMS[self.checksum](b for i, b in enumerate(data) if i != position)
