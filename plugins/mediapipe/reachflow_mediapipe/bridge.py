"""Running BlazePose on one frame in N and bridging the frames between.

On a slow CPU the landmark network is the cost of a frame, and neither a smaller input
(the network resizes every crop to 256 × 256 anyway) nor a crop around the hand (the
network needs the body to place a wrist) makes it cheaper: ``benchmarks/
bench_perception.py`` measures both. What does cut the work is not running it on every
frame. :class:`Bridge` decides which frames the model sees and, on the others, places
the keypoint where the last two model answers say it is heading (constant velocity in
pixels, from their times), so the localizer still reads the real depth at that pixel.

It never bridges from nothing: the model runs again whenever its last answer was no
keypoint, and a bridged keypoint that falls outside the image is no keypoint. Bridged
confidence is the last model answer's, so ``min_confidence`` applies as before.
"""

from __future__ import annotations

from dataclasses import dataclass

from reachflow.api import Keypoint


@dataclass(frozen=True)
class _Answer:
    t: float
    keypoint: Keypoint


class Bridge:
    """Which frames run the model (one in ``every``), and the keypoint of the rest."""

    def __init__(self, every: int) -> None:
        if every < 1:
            raise ValueError("every must be at least 1")
        self.every = every
        self._since_model = every  # the first frame always runs the model
        self._last: _Answer | None = None
        self._before: _Answer | None = None

    def wants_model(self) -> bool:
        """True when this frame must go through the model."""
        return self.every == 1 or self._last is None or self._since_model >= self.every

    def observed(self, t: float, keypoint: Keypoint | None) -> None:
        """The model's answer for the frame at ``t``."""
        self._since_model = 1
        if keypoint is None:
            self._last = self._before = None
            return
        self._before, self._last = self._last, _Answer(t, keypoint)

    def bridged(self, t: float, size: tuple[int, int]) -> Keypoint | None:
        """The keypoint of a frame the model skipped, at ``t``, in an image of ``size``."""
        self._since_model += 1
        last, before = self._last, self._before
        if last is None:
            return None
        u, v = last.keypoint.u, last.keypoint.v
        if before is not None and last.t > before.t:
            scale = (t - last.t) / (last.t - before.t)
            u += (last.keypoint.u - before.keypoint.u) * scale
            v += (last.keypoint.v - before.keypoint.v) * scale
        width, height = size
        if not (-0.5 <= u <= width - 0.5 and -0.5 <= v <= height - 0.5):
            return None
        return Keypoint(u, v, last.keypoint.confidence)
