"""Frames → keypoint → 3-D point → hand samples, latest frame first.

A live sensor delivers 30 frames a second whether or not the pose model keeps up. The
thesis dropped frames that arrived while the network was busy; a queue instead would
grow without bound and make every decision later than the one before. So frames from a
live (or paced) source go through a one-frame mailbox: a new frame replaces the one
waiting, and the replaced frame is counted as dropped. A replay on the simulated clock
processes every frame, in order, on the run's thread, so its events do not depend on
how fast the machine is.

Each processed frame gives exactly one :class:`HandSample`: a position, or ``None``
when the keypoint was not found or its depth was not trusted (the tracker and the
dispatcher need to know the hand is not seen, not just see fewer samples).
"""

from __future__ import annotations

import queue
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from reachflow.components import PoseModel, Source
from reachflow.perception.frames import Frame
from reachflow.samples import HandSample

if TYPE_CHECKING:
    from reachflow.perception.localize import Localizer

IDLE_POLL_S = 0.05
"""How often the run's thread wakes while a live sensor delivers nothing, so timers
(perception lost, resume) still fire on the wall clock."""


class _End:
    """The reader thread's last word: the data ended, or the source raised."""

    def __init__(self, error: BaseException | None = None) -> None:
        self.error = error


class LatestFrameSlot:
    """A one-frame mailbox between a reader thread and the processing thread.

    ``put`` never blocks: it replaces a frame still waiting, and counts it as dropped.
    ``finish`` marks the end of the data (or the reader's error) without dropping the
    frame still waiting. ``take`` blocks up to ``timeout`` and returns the newest frame,
    ``None`` on timeout, or the end marker once no frame is left.
    """

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._frame: Frame | None = None
        self._end: _End | None = None
        self.dropped = 0

    def put(self, frame: Frame) -> None:
        with self._cond:
            if self._frame is not None:
                self.dropped += 1
            self._frame = frame
            self._cond.notify()

    def finish(self, end: _End) -> None:
        with self._cond:
            if self._end is None:
                self._end = end
            self._cond.notify()

    def take(self, timeout: float) -> Frame | _End | None:
        with self._cond:
            if self._frame is None and self._end is None:
                self._cond.wait(timeout)
            if self._frame is not None:
                frame, self._frame = self._frame, None
                return frame
            return self._end


@dataclass
class _StageTimes:
    """Per-stage wall times in milliseconds, for the summary's perception figures."""

    pose_ms: list[float] = field(default_factory=list)
    localize_ms: list[float] = field(default_factory=list)

    def figures(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name, values in (("pose", self.pose_ms), ("localize", self.localize_ms)):
            if values:
                arr = np.asarray(values)
                out[f"{name}_ms_p50"] = round(float(np.percentile(arr, 50)), 3)
                out[f"{name}_ms_p99"] = round(float(np.percentile(arr, 99)), 3)
        return out


class FramePipeline:
    """Turns a frame source into hand samples through a pose model and a localizer.

    ``latest_first`` selects the live behaviour (reader thread + one-frame mailbox);
    without it every frame is processed on the caller's thread, in order.
    """

    def __init__(
        self,
        source: Source,
        pose_model: PoseModel,
        localizer: Localizer,
        *,
        latest_first: bool,
        emit: Callable[..., Any],
        frames: Callable[[], Iterator[Frame]] | None = None,
    ) -> None:
        """``frames`` replaces ``source.frames`` as the supply (a recording tap wraps it)."""
        self.source = source
        self._supply = frames or source.frames
        self.pose_model = pose_model
        self.localizer = localizer
        self.latest_first = latest_first
        self._emit = emit
        self._times = _StageTimes()
        self._outcomes: Counter[str] = Counter()
        self._processed = 0
        self._slot: LatestFrameSlot | None = None
        self._pending_events: queue.SimpleQueue[tuple[tuple[Any, ...], dict[str, Any]]] = (
            queue.SimpleQueue()
        )

    # ----------------------------------------------------------------- samples

    def samples(self) -> Iterator[HandSample | None]:
        """Hand samples in time order; ``None`` is an idle tick (live sources only)."""
        if self.latest_first:
            yield from self._live()
        else:
            for frame in self._supply():
                yield self.process(frame)

    def process(self, frame: Frame) -> HandSample:
        """One frame → one hand sample (``position`` None when the hand is not seen)."""
        self._processed += 1
        start = time.perf_counter()
        keypoint = self.pose_model.detect(frame)
        self._times.pose_ms.append((time.perf_counter() - start) * 1000.0)
        if keypoint is None:
            self._outcomes["no keypoint"] += 1
            return HandSample(frame.t, None, 0.0)
        start = time.perf_counter()
        located = self.localizer.locate(frame, keypoint)
        self._times.localize_ms.append((time.perf_counter() - start) * 1000.0)
        self._outcomes[located.reason] += 1
        if located.point is None:
            return HandSample(frame.t, None, keypoint.confidence)
        x, y, z = located.point
        return HandSample(frame.t, (float(x), float(y), float(z)), keypoint.confidence)

    def _live(self) -> Iterator[HandSample | None]:
        slot = self._slot = LatestFrameSlot()
        stop = threading.Event()
        context = self.source.context
        run_emit = context.emit

        def queued_emit(type: str, **fields: Any) -> None:
            # Events are the run thread's job: the bus and the outputs are not shared.
            self._pending_events.put(((type,), fields))

        def read() -> None:
            try:
                for frame in self._supply():
                    slot.put(frame)
                    if stop.is_set():
                        break
                slot.finish(_End())
            except BaseException as exc:  # handed to the run's thread, raised there
                slot.finish(_End(exc))

        context.emit = queued_emit
        reader = threading.Thread(target=read, name="reachflow-frames", daemon=True)
        reader.start()
        try:
            while True:
                self._flush_events()
                item = slot.take(IDLE_POLL_S)
                self._flush_events()
                if item is None:
                    yield None
                elif isinstance(item, _End):
                    if item.error is not None:
                        raise item.error
                    return
                else:
                    yield self.process(item)
        finally:
            stop.set()
            context.emit = run_emit
            self._flush_events()

    def _flush_events(self) -> None:
        while True:
            try:
                args, fields = self._pending_events.get_nowait()
            except queue.Empty:
                return
            self._emit(*args, **fields)

    # ----------------------------------------------------------------- figures

    def figures(self) -> dict[str, Any]:
        """The perception figures of the run's summary."""
        dropped = self._slot.dropped if self._slot is not None else 0
        return {
            "frames_processed": self._processed,
            "frames_dropped": dropped,
            "frame_outcomes": dict(sorted(self._outcomes.items())),
            **self._times.figures(),
        }

