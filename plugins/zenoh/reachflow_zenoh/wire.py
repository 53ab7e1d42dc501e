"""What travels on a hand key: one JSON object per message.

A sample::

    {"t": 12.345, "position": [0.3, 0.0, 0.8], "confidence": 1.0,
     "seq": 17, "clock": "simulated"}

``t`` is the sensor's time in seconds, ``position`` ``[x, y, z]`` in metres in the
workcell frame (``null`` when the hand was lost), ``confidence`` the sensor's. ``seq``
counts from 0, so a receiver can tell a lost message from a quiet sensor. ``clock``
says what ``t`` is: ``simulated`` when the publisher replays on a simulated clock (the
receiving run's clock then follows ``t``, so the split run gives the one-process run's
events), ``wall`` for a live sensor (the receiver stamps samples with its own wall
clock on arrival).

The end of the stream::

    {"end": true, "t": 40.0, "samples": 1201, "clock": "simulated", "reason": "data ended"}

Anything else on the key (not JSON, a missing field, a wrong type, more than
:data:`MAX_MESSAGE_BYTES`) is malformed: counted and ignored by the receiver.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from reachflow.api import HandSample

MAX_MESSAGE_BYTES = 64 * 1024
"""A sample is under 200 bytes; anything this large is not one (and is never parsed)."""

CLOCKS = ("simulated", "wall")


class Malformed(ValueError):
    """A message on the key that is not a sample or an end marker; says what is wrong."""


@dataclass(frozen=True)
class EndOfStream:
    """The publisher's sensor ended: no more samples will come on this key."""

    t: float | None
    samples: int
    clock: str
    reason: str


@dataclass(frozen=True)
class WireSample:
    """A decoded sample with what the wire adds to a :class:`HandSample`."""

    sample: HandSample
    seq: int | None
    clock: str


def encode_sample(sample: HandSample, seq: int, clock: str) -> bytes:
    position = None if sample.position is None else [float(v) for v in sample.position]
    return json.dumps(
        {"t": float(sample.t), "position": position, "confidence": float(sample.confidence),
         "seq": seq, "clock": clock},
        separators=(",", ":"),
    ).encode()


def encode_end(t: float | None, samples: int, clock: str, reason: str) -> bytes:
    return json.dumps(
        {"end": True, "t": t, "samples": samples, "clock": clock, "reason": reason},
        separators=(",", ":"),
    ).encode()


def decode(payload: bytes) -> WireSample | EndOfStream:
    """One message; raises :class:`Malformed` with the reason."""
    if len(payload) > MAX_MESSAGE_BYTES:
        raise Malformed(f"{len(payload)} bytes, more than {MAX_MESSAGE_BYTES}")
    try:
        data = json.loads(payload)
    except (ValueError, UnicodeDecodeError) as exc:
        raise Malformed(f"not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise Malformed("not a JSON object")
    clock = data.get("clock", "wall")
    if clock not in CLOCKS:
        raise Malformed(f"clock {clock!r} is neither 'simulated' nor 'wall'")
    if data.get("end") is True:
        t = data.get("t")
        return EndOfStream(
            _number(t, "t") if t is not None else None,
            int(_number(data.get("samples", 0), "samples")),
            clock,
            str(data.get("reason", "")),
        )
    t = _number(data.get("t"), "t")
    confidence = _number(data.get("confidence", 1.0), "confidence")
    position = data.get("position")
    if position is not None:
        if not isinstance(position, list) or len(position) != 3:
            raise Malformed("position is neither [x, y, z] nor null")
        position = tuple(_number(v, "position") for v in position)
    seq = data.get("seq")
    if seq is not None and (not isinstance(seq, int) or isinstance(seq, bool)):
        raise Malformed("seq is not an integer")
    return WireSample(HandSample(t, position, confidence), seq, clock)


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise Malformed(f"{name} is not a number")
    number = float(value)
    if not math.isfinite(number):
        raise Malformed(f"{name} is not finite")
    return number
