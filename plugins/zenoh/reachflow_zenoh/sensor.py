"""The ``zenoh`` sensor type: hand samples that ``reachflow publish`` puts on a key.

The receiving half of a split workcell: the camera and pose model run on an edge box
(``reachflow publish``), the tracker, prediction and robot here.

**Which clock.** A run's clock is chosen before it starts, and the supervisor arms its
perception timer at the clock's start, so the sensor waits (up to ``wait_s``) for the
first message before the run begins, and reads its ``clock`` field:

- ``simulated`` (a replay on the publisher's side): the run's clock is a simulated one
  that starts at the first sample's ``t`` and follows the samples' ``t``, exactly as
  the replay does in one process, so the split run gives the same events.
- ``wall`` (a live sensor): the run's clock is the wall clock, and each sample is
  stamped with it when it arrives; silence on the key is what a silent Kinect is: no
  hand data, so the robot pauses after ``tracking.hand_lost_s``.

``clock: wall`` in the options skips the wait (the robot PC may come up first).

**A publisher that dies.** After ``silence_s`` of wall time without a message the
sensor emits ``sensor`` ``lost`` and says why; on a simulated clock time then moves
with the wall clock from the last sample, so the perception-lost hold fires there too.
When samples come back it emits ``recovered``, and a publisher that restarted its replay
from the beginning is shifted so that time never runs backwards.

Messages that are not samples (not JSON, wrong fields, oversized) are counted
(``zenoh_malformed`` in the summary) and ignored, with one warning.
"""

from __future__ import annotations

import contextlib
import queue
import threading
import time
from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any, Literal

from reachflow.api import (
    Clock,
    ComponentContext,
    ComponentError,
    HandSample,
    SimulatedClock,
    Source,
    WallClock,
    option,
)
from reachflow_zenoh.options import KEY_PATTERN, ZenohSettings
from reachflow_zenoh.transport import endpoints_from_settings, open_session
from reachflow_zenoh.wire import EndOfStream, Malformed, WireSample, decode

if TYPE_CHECKING:
    import zenoh

IDLE_TICK_S = 0.05
"""How often the run's thread wakes while the key is quiet, so that timers still fire."""

Arrival = tuple[float, bytes]
"""(monotonic time of arrival, payload)."""


def default_key(workcell_name: str) -> str:
    """The key ``reachflow publish`` uses for a workcell when ``--key`` is not given."""
    return f"reachflow/{workcell_name}/hand"


class ZenohSource(Source):
    """Hand samples from a Zenoh key, as ``reachflow publish`` sends them."""

    type_name = "zenoh"
    kind = "sensor"
    produces = "positions"
    emits = ("sensor", "warning")
    description = (
        "Hand samples from a Zenoh key, as `reachflow publish` sends them (the sensing "
        "stream of a workcell on another machine); the run ends at the end-of-stream marker."
    )

    class Settings(ZenohSettings):
        key: str | None = option(
            None,
            pattern=KEY_PATTERN,
            description="The key the samples come on (no wildcards).",
            default_text="`reachflow/<workcell name>/hand`, what `reachflow publish` uses",
        )
        clock: Literal["auto", "simulated", "wall"] = option(
            "auto",
            description="auto: the publisher's (its first message says: a replay's "
            "simulated time, followed sample by sample, or the wall clock); wall: the "
            "wall clock without waiting for the first message.",
        )
        wait_s: float = option(
            30.0,
            exclusive_minimum=0,
            description="Seconds to wait for the first message before the run starts "
            "(clock auto or simulated); the run fails, saying so, when none comes.",
        )
        silence_s: float = option(
            1.0,
            exclusive_minimum=0,
            description="Wall seconds without a message after which the sensor reports "
            "the publisher lost (a sensor event); the robot pauses after hand_lost_s.",
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.key = self.settings.key or default_key(context.workcell.name)
        self._session: zenoh.Session | None = None
        self._subscriber: Any = None
        self._queue: queue.SimpleQueue[Arrival] = queue.SimpleQueue()
        self._pending: list[Arrival] = []
        self._mode = "wall"
        self.received = 0
        self.malformed = 0
        self.missing = 0
        self.lost_periods = 0
        self.end: EndOfStream | None = None
        self._next_seq: int | None = None
        self._lock = threading.Lock()

    # ------------------------------------------------------------------ lifecycle

    def _connect(self) -> None:
        if self._session is not None:
            return
        endpoints = endpoints_from_settings(self.settings, self.context.resolve)
        session = open_session(endpoints, f"key {self.key}")
        self._session = session
        put = self._queue.put

        def arrived(sample: Any) -> None:  # on a Zenoh thread: only queue it
            put((time.monotonic(), sample.payload.to_bytes()))

        try:
            self._subscriber = session.declare_subscriber(self.key, arrived)
        except Exception as exc:
            self.close()
            raise ComponentError(f"cannot subscribe to {self.key}: {exc}") from None

    def make_clock(self) -> Clock:
        """Subscribe, then choose the clock (the module docstring says how)."""
        self._connect()
        if self.settings.clock == "wall":
            self._mode = "wall"
            return WallClock()
        first = self._first_message()
        mode = first.clock if self.settings.clock == "auto" else self.settings.clock
        self._mode = mode
        if mode == "wall":
            return WallClock()
        start = first.sample.t if isinstance(first, WireSample) else (first.t or 0.0)
        return SimulatedClock(start=start)

    def _first_message(self) -> WireSample | EndOfStream:
        """The first well-formed message, kept to be replayed as the first sample."""
        deadline = time.monotonic() + self.settings.wait_s
        while True:
            remaining = deadline - time.monotonic()
            try:
                arrival = self._queue.get(timeout=max(remaining, 0.0))
            except queue.Empty:
                raise ComponentError(
                    f"no message on {self.key} within wait_s={self.settings.wait_s:g} s "
                    f"({endpoints_from_settings(self.settings, self.context.resolve).describe()}):"
                    " start `reachflow publish` on the sensor's machine with the same key, "
                    "and check that one side listens where the other connects"
                ) from None
            self._pending.append(arrival)
            try:
                return decode(arrival[1])
            except Malformed:
                continue  # counted when samples() reaches it

    def close(self) -> None:
        with self._lock:
            subscriber, session = self._subscriber, self._session
            self._subscriber = self._session = None
        if subscriber is not None:
            with contextlib.suppress(Exception):  # the session's close releases it too
                subscriber.undeclare()
        if session is not None:
            session.close()

    # ------------------------------------------------------------------ Source

    def samples(self) -> Iterator[HandSample | None]:  # type: ignore[override]
        """Samples as they arrive; ``None`` while the key is quiet (an idle tick, so the
        run's timers fire); returns at the end marker."""
        if self._session is None:
            raise ComponentError("the zenoh sensor was not opened")
        clock = self.context.clock
        follow = self._mode == "simulated"
        last_arrival = time.monotonic()
        last_t = clock.now()
        offset = 0.0
        lost = False
        while True:
            arrival = self._next(IDLE_TICK_S)
            if arrival is None:
                silent = time.monotonic() - last_arrival
                if silent >= self.settings.silence_s:
                    if not lost:
                        lost = True
                        self.lost_periods += 1
                        self._say_lost(silent)
                    if follow:  # time moves with the wall clock while the publisher is gone
                        clock.advance_to(last_t + silent)
                yield None
                continue
            at, payload = arrival
            last_arrival = at
            try:
                message = decode(payload)
            except Malformed as exc:
                self._malformed(str(exc))
                continue
            if isinstance(message, EndOfStream):
                self.end = message
                self._check_end(message)
                return
            if lost:
                lost = False
                self.context.emit(
                    "sensor", status="recovered",
                    message=f"hand samples on {self.key} again",
                )
            self._count(message)
            sample = message.sample
            if follow:
                t = sample.t + offset
                if t < clock.now():  # after a gap, or a publisher that started over
                    offset += clock.now() - t
                    t = clock.now()
            else:
                t = max(clock.now() - (time.monotonic() - at), last_t)
            last_t = t
            yield HandSample(t, sample.position, sample.confidence)

    def _next(self, timeout: float) -> Arrival | None:
        if self._pending:
            return self._pending.pop(0)
        try:
            return self._queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def _count(self, message: WireSample) -> None:
        self.received += 1
        if message.seq is None:
            return
        if self._next_seq is not None and message.seq > self._next_seq:
            self.missing += message.seq - self._next_seq
        self._next_seq = message.seq + 1

    def _say_lost(self, silent: float) -> None:
        hand_lost_s = self.context.workcell.tracking.hand_lost_s
        self.context.emit(
            "sensor", status="lost",
            message=f"no hand samples on {self.key} for {silent:.1f} s: the publisher "
            f"stopped or the link is down; the robot pauses {hand_lost_s:g} s after the "
            "last hand sample (tracking.hand_lost_s)",
        )

    def _malformed(self, why: str) -> None:
        self.malformed += 1
        if self.malformed == 1:
            self.context.emit(
                "warning",
                message=f"ignored a malformed message on {self.key}: {why} "
                "(further ones are only counted: zenoh_malformed in the summary)",
            )

    def _check_end(self, end: EndOfStream) -> None:
        if end.reason not in ("data ended", ""):
            self.context.emit(
                "warning", message=f"the publisher on {self.key} ended: {end.reason}"
            )
        if end.samples != self.received:
            self.context.emit(
                "warning",
                message=f"the publisher on {self.key} sent {end.samples} samples and "
                f"{self.received} arrived",
            )

    def figures(self) -> dict[str, Any]:
        return {
            "zenoh_samples": self.received,
            "zenoh_missing": self.missing,
            "zenoh_malformed": self.malformed,
            "zenoh_lost_periods": self.lost_periods,
            "zenoh_end": self.end is not None,
        }
