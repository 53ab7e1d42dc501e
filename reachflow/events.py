"""The run's event stream: one ordered sequence, fanned out to subscribers and outputs.

``emit(type, **fields)`` stamps the event with the clock's time and builds its typed
record (:mod:`reachflow.event_records`). Subscribers inside the run receive the record;
the outputs (``reachflow_event``) receive its JSON-compatible dict, which is also what
``emit`` returns. Emission is queued: an event emitted by a subscriber while another
event is being delivered is delivered after it, so every subscriber and every output
sees the same order.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Collection
from typing import Any

from reachflow.clock import Clock
from reachflow.components import Event
from reachflow.event_records import EventRecord, make_event

Subscriber = Callable[[EventRecord], None]
Publisher = Callable[[Event], None]


class EventBus:
    """Stamps events with the clock's time and delivers them in order."""

    def __init__(self, clock: Clock, publish: Publisher | None = None) -> None:
        self._clock = clock
        self._publish = publish
        self._subscribers: list[tuple[Subscriber, frozenset[str] | None]] = []
        """Each subscriber with the types it wants (None: all), in subscription order."""
        self._by_type: dict[str, tuple[Subscriber, ...]] = {}
        """Who gets each event type, worked out once per type: a run emits tens of
        thousands of events, and asking every subscriber about every one of them was a
        tenth of a busy replay."""
        self._pending: deque[tuple[EventRecord, Event]] = deque()
        self._delivering = False

    def subscribe(self, subscriber: Subscriber, types: Collection[str] = ("*",)) -> None:
        """Deliver events of ``types`` (``"*"``: all) to ``subscriber``, in the order of
        subscription; subscribers see an event before the outputs do."""
        self._subscribers.append((subscriber, None if "*" in types else frozenset(types)))
        self._by_type.clear()

    def _receivers(self, type: str) -> tuple[Subscriber, ...]:
        receivers = self._by_type.get(type)
        if receivers is None:
            receivers = tuple(
                s for s, wanted in self._subscribers if wanted is None or type in wanted
            )
            self._by_type[type] = receivers
        return receivers

    def emit(self, type: str, **fields: Any) -> Event:
        record = make_event(type, round(self._clock.now(), 6), fields)
        event = record.as_dict()
        self._pending.append((record, event))
        if not self._delivering:
            self._drain()
        return event

    def _drain(self) -> None:
        self._delivering = True
        try:
            while self._pending:
                record, event = self._pending.popleft()
                for subscriber in self._receivers(record.type):
                    subscriber(record)
                if self._publish is not None:
                    self._publish(event)
        finally:
            self._delivering = False
            self._pending.clear()
