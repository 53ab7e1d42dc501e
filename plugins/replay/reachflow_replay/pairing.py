"""Approximate-time pairing of a colour stream with a depth stream, as they stream in.

A Kinect's colour and depth cameras are not triggered together, and ROS stamps each
image separately, so a replay has to decide which depth image belongs to which colour
image. The rule here: each colour image pairs with the nearest unused depth image whose
stamp is within ``slop_s`` of its own; pairs keep both streams' order (a depth image
older than the last one paired is never used, nor a colour image that arrives after a
later one was decided). Everything left over is dropped and
counted, because the thesis lost up to a third of its frames at this step without
noticing.

Streaming: a colour image is decided as soon as a depth image later than its stamp +
``slop_s`` has arrived (nothing nearer can come after it, given each stream's stamps
increase), or when the streams end. ``max_pending`` bounds how many colour images wait
for a late depth stream; past it the oldest is decided with what has arrived.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Generic, TypeVar

C = TypeVar("C")
D = TypeVar("D")


@dataclass(frozen=True)
class Pair(Generic[C, D]):
    """A colour item and the depth item paired with it; ``t`` is the colour's time."""

    t: float
    color: C
    depth: D
    depth_t: float


class ApproximateTimePairer(Generic[C, D]):
    """Feed colour and depth items in arrival order; collect the pairs each call returns."""

    def __init__(self, slop_s: float, *, max_pending: int = 64) -> None:
        if slop_s < 0:
            raise ValueError("slop_s must not be negative")
        self.slop_s = slop_s
        self.max_pending = max_pending
        self.paired = 0
        self.color_dropped = 0
        self.depth_dropped = 0
        self._color_times: list[float] = []
        self._colors: list[C] = []
        self._depth_times: list[float] = []
        self._depths: list[D] = []
        self._last_color_t = float("-inf")
        self._finished = False

    @property
    def colors_seen(self) -> int:
        return self.paired + self.color_dropped + len(self._colors)

    @property
    def depths_seen(self) -> int:
        return self.paired + self.depth_dropped + len(self._depths)

    def push_color(self, t: float, item: C) -> list[Pair[C, D]]:
        at = bisect.bisect_left(self._color_times, t)
        duplicate = at < len(self._color_times) and self._color_times[at] == t
        if t <= self._last_color_t or duplicate:
            self.color_dropped += 1  # too late: a later image was already decided
            return []
        self._color_times.insert(at, t)  # a slightly late one still takes its place
        self._colors.insert(at, item)
        return self._decide()

    def push_depth(self, t: float, item: D) -> list[Pair[C, D]]:
        at = bisect.bisect_right(self._depth_times, t)
        self._depth_times.insert(at, t)
        self._depths.insert(at, item)
        return self._decide()

    def finish(self) -> list[Pair[C, D]]:
        """Both streams ended: decide every waiting colour image, drop unused depth."""
        self._finished = True
        pairs = self._decide()
        self.depth_dropped += len(self._depths)
        self._depths.clear()
        self._depth_times.clear()
        return pairs

    def _decide(self) -> list[Pair[C, D]]:
        pairs: list[Pair[C, D]] = []
        while self._colors:
            t, color = self._color_times[0], self._colors[0]
            self._drop_depths_before(t - self.slop_s)
            settled = self._depth_times and self._depth_times[-1] > t + self.slop_s
            if not (settled or self._finished or len(self._colors) > self.max_pending):
                break
            del self._color_times[0], self._colors[0]
            self._last_color_t = t
            best = self._nearest(t)
            if best is None:
                self.color_dropped += 1
                continue
            depth_t, depth = self._depth_times[best], self._depths[best]
            self.depth_dropped += best  # older, unused depth images can never pair now
            del self._depth_times[: best + 1]
            del self._depths[: best + 1]
            self.paired += 1
            pairs.append(Pair(t, color, depth, depth_t))
        return pairs

    def _nearest(self, t: float) -> int | None:
        best, best_gap = None, self.slop_s
        for i, depth_t in enumerate(self._depth_times):
            if depth_t > t + self.slop_s:
                break
            gap = abs(depth_t - t)
            if gap <= best_gap and (best is None or gap < best_gap):
                best, best_gap = i, gap
        return best

    def _drop_depths_before(self, limit: float) -> None:
        cut = bisect.bisect_left(self._depth_times, limit)
        if cut:
            self.depth_dropped += cut
            del self._depth_times[:cut]
            del self._depths[:cut]
