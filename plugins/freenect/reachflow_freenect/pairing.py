"""Pairs the Kinect's colour and depth frames by the device's own timestamps.

libfreenect delivers the two streams separately, each at 30 Hz, with a timestamp from
the camera's clock on every frame. A colour frame and a depth frame belong together
when their timestamps are within half a frame period; the period is learnt from the
timestamps themselves (so nothing assumes the clock's tick rate). A frame that finds no
partner (its partner was lost on the USB bus) is dropped and counted, never paired with
the frame after: a wrist found in one image must get the depth of the same moment.
The first frame of each stream can go unpaired while the period is being learnt.
"""

from __future__ import annotations

import statistics
from collections import deque
from dataclasses import dataclass
from typing import Any

TIMESTAMP_MODULUS = 1 << 32
"""libfreenect's timestamps are ``uint32_t`` and wrap around."""
PERIOD_WINDOW = 9


def tick_difference(a: int, b: int) -> int:
    """``a - b`` for wrapping 32-bit timestamps (positive when ``a`` is later)."""
    d = (int(a) - int(b)) % TIMESTAMP_MODULUS
    return d - TIMESTAMP_MODULUS if d >= TIMESTAMP_MODULUS // 2 else d


@dataclass(frozen=True)
class Stamped:
    """One frame of one stream: the image (already copied), its timestamp, arrival time."""

    image: Any
    timestamp: int
    arrived: float


@dataclass(frozen=True)
class Pair:
    rgb: Stamped
    depth: Stamped


class _Period:
    """The median of the last few timestamp steps of one stream."""

    def __init__(self) -> None:
        self._last: int | None = None
        self._steps: deque[int] = deque(maxlen=PERIOD_WINDOW)

    def add(self, timestamp: int) -> None:
        if self._last is not None:
            step = tick_difference(timestamp, self._last)
            if step > 0:  # a repeated or backwards stamp (a replay restarting) says nothing
                self._steps.append(step)
        self._last = timestamp

    @property
    def ticks(self) -> float | None:
        return statistics.median(self._steps) if self._steps else None


class FramePairer:
    """Feed frames in arrival order with :meth:`add`; it returns a :class:`Pair` when
    one completes. ``unpaired`` counts frames dropped for lack of a partner."""

    STREAMS = ("rgb", "depth")

    def __init__(self) -> None:
        self._pending: dict[str, Stamped | None] = {"rgb": None, "depth": None}
        self._periods = {"rgb": _Period(), "depth": _Period()}
        self.unpaired = 0

    def tolerance(self) -> float | None:
        """Half the shorter of the two streams' periods, in ticks; None until known."""
        known = [p.ticks for p in self._periods.values() if p.ticks is not None]
        return min(known) / 2.0 if known else None

    def add(self, stream: str, frame: Stamped) -> Pair | None:
        other_stream = "depth" if stream == "rgb" else "rgb"
        self._periods[stream].add(frame.timestamp)
        if self._pending[stream] is not None:  # the previous one never found a partner
            self._drop(stream)
        other = self._pending[other_stream]
        tolerance = self.tolerance()
        if other is None or tolerance is None:
            self._pending[stream] = frame
            return None
        gap = tick_difference(frame.timestamp, other.timestamp)
        if abs(gap) <= tolerance:
            self._pending[other_stream] = None
            return Pair(frame, other) if stream == "rgb" else Pair(other, frame)
        if gap > 0:
            # The other stream's frame is older than half a period: its partner is gone.
            self._drop(other_stream)
            self._pending[stream] = frame
        else:
            # This frame is older than the other's pending one: its partner has passed.
            self.unpaired += 1
        return None

    def reset(self) -> None:
        """Forget pending frames and periods (after the device was reopened)."""
        for stream in self.STREAMS:
            if self._pending[stream] is not None:
                self._drop(stream)
        self._periods = {"rgb": _Period(), "depth": _Period()}

    def _drop(self, stream: str) -> None:
        self._pending[stream] = None
        self.unpaired += 1
