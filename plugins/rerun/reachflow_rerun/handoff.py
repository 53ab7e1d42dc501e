"""The hand-off from the run's thread to the logging thread: buffer, batch, never stall.

Rerun's logging calls cost tens of microseconds each (serialising to Arrow), more than
the whole tracker spends on a sample, and a viewer on the other end of a socket can be
slower still. So the run's thread only appends a small tuple to a list; every
:data:`BATCH_EVENTS` events, or once a batch spans :data:`BATCH_S` of the run's clock,
the list goes to a bounded queue that one worker thread drains into the sink.

When the queue is full the sink is too slow. Then a *dropping* hand-off discards the
batch's hand samples (counted in :attr:`Handoff.dropped`) and carries its other events
(areas, predictions, robot states: rare, and what the view must not lose) into the next
batch; a *waiting* hand-off blocks until there is room, which is right on a simulated
clock, where nothing is late and a saved session should be complete and deterministic.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
from collections.abc import Callable, Sequence
from typing import Any

Item = tuple[Any, ...]
"""``(kind, t, ...)``: one event, reduced to what the view draws (see ``output.py``)."""
HAND = "hand"
"""The only kind that may be dropped: one sample among 30 a second."""
BATCH_EVENTS = 256
BATCH_S = 0.1
"""A batch goes to the worker at this many events, or (on a live run, where someone may
be watching) when it spans this much run time: a viewer then lags by a tenth of a second."""
MAX_CARRIED = 100_000
"""Events other than hand samples kept while the sink is stuck; beyond, they drop too."""

_log = logging.getLogger(__name__)


class Handoff:
    """One producer (the run's thread), one consumer (a worker thread) calling ``sink``."""

    def __init__(
        self,
        sink: Callable[[Sequence[Item]], None],
        capacity: int,
        *,
        wait: bool,
        latency_s: float | None = BATCH_S,
    ) -> None:
        self._sink = sink
        self._latency_s = math.inf if latency_s is None else latency_s
        self._queue: queue.Queue[list[Item] | None] = queue.Queue(maxsize=capacity)
        self._wait = wait
        self._pending: list[Item] = []
        self._first_t: float | None = None
        self.dropped: dict[str, int] = {}
        """Events dropped, by kind (only ``hand`` unless the sink was stuck for long)."""
        self.error: BaseException | None = None
        """The first exception the sink raised; later batches are then discarded."""
        self.batches = 0
        self.last_t: float | None = None
        """The time of the last event put, for what is logged after the run."""
        self._worker = threading.Thread(target=self._drain, name="reachflow-rerun", daemon=True)
        self._worker.start()

    # ------------------------------------------------------------------ run's thread

    def put(self, item: Item) -> None:
        """Keep ``item``; hand the batch over when it is full or old enough. O(1)."""
        pending = self._pending
        pending.append(item)
        self.last_t = item[1]
        if self._first_t is None:
            self._first_t = item[1]
        elif len(pending) >= BATCH_EVENTS or item[1] - self._first_t >= self._latency_s:
            self._hand_over()

    def _hand_over(self) -> None:
        batch, self._pending, self._first_t = self._pending, [], None
        if self._wait:
            self._queue.put(batch)
            return
        try:
            self._queue.put_nowait(batch)
        except queue.Full:
            self._drop(batch)

    def _drop(self, batch: list[Item]) -> None:
        kept = [item for item in batch if item[0] != HAND]
        self._count(HAND, len(batch) - len(kept))
        room = MAX_CARRIED - len(self._pending)
        if len(kept) > room:
            for item in kept[max(room, 0):]:
                self._count(item[0], 1)
            kept = kept[: max(room, 0)]
        self._pending = kept + self._pending
        self._first_t = self._pending[0][1] if self._pending else None

    def _count(self, kind: str, n: int) -> None:
        if n:
            self.dropped[kind] = self.dropped.get(kind, 0) + n

    @property
    def dropped_total(self) -> int:
        return sum(self.dropped.values())

    def close(self, timeout_s: float) -> bool:
        """Hand over what is left and wait for the worker; False if it did not finish in
        ``timeout_s`` (what it had not written is then lost, and counted)."""
        if self._pending:
            batch, self._pending, self._first_t = self._pending, [], None
            try:
                self._queue.put(batch, timeout=timeout_s)
            except queue.Full:
                for item in batch:
                    self._count(item[0], 1)
        try:
            self._queue.put(None, timeout=timeout_s)
        except queue.Full:
            return False
        self._worker.join(timeout_s)
        return not self._worker.is_alive()

    # ------------------------------------------------------------------ worker

    def _drain(self) -> None:
        while (batch := self._queue.get()) is not None:
            if self.error is not None:
                continue  # keep emptying the queue: the run must never wait on a dead sink
            try:
                self._sink(batch)
                self.batches += 1
            except Exception as exc:  # reported by the output when it closes
                _log.warning("rerun: logging failed, the rest of the run is not drawn: %s", exc)
                self.error = exc
