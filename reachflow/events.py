"""The run's event stream: one ordered sequence, fanned out to subscribers and outputs.

Events are plain JSON-compatible dicts with ``t`` (run clock) and ``type``; their fields
are described by ``schemas/events.schema.json``. Emission is queued: an event emitted by
a subscriber while another event is being delivered is delivered after it, so every
subscriber and every output sees the same order.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Collection
from typing import Any

from reachflow.clock import Clock
from reachflow.components import Event

Subscriber = Callable[[Event], None]


class EventBus:
    """Stamps events with the clock's time and delivers them in order."""

    def __init__(self, clock: Clock, publish: Subscriber | None = None) -> None:
        self._clock = clock
        self._publish = publish
        self._subscribers: list[Subscriber] = []
        self._pending: deque[Event] = deque()
        self._delivering = False

    def subscribe(self, subscriber: Subscriber, types: Collection[str] = ("*",)) -> None:
        """Deliver events of ``types`` (``"*"``: all) to ``subscriber``, in the order of
        subscription; subscribers see an event before the outputs do."""
        if "*" in types:
            self._subscribers.append(subscriber)
            return
        wanted = frozenset(types)

        def filtered(event: Event) -> None:
            if event["type"] in wanted:
                subscriber(event)

        self._subscribers.append(filtered)

    def emit(self, type: str, **fields: Any) -> Event:
        event: Event = {"t": round(self._clock.now(), 6), "type": type, **fields}
        self._pending.append(event)
        if not self._delivering:
            self._drain()
        return event

    def _drain(self) -> None:
        self._delivering = True
        try:
            while self._pending:
                event = self._pending.popleft()
                for subscriber in self._subscribers:
                    subscriber(event)
                if self._publish is not None:
                    self._publish(event)
        finally:
            self._delivering = False
            self._pending.clear()
