"""The event bus delivers one ordered stream, also for events emitted while delivering."""

from __future__ import annotations

from reachflow.clock import SimulatedClock
from reachflow.events import EventBus


def test_events_emitted_by_a_subscriber_are_delivered_after_the_current_one_to_everyone():
    clock = SimulatedClock()
    published: list[str] = []
    bus = EventBus(clock, publish=lambda e: published.append(e["type"]))
    first_seen: list[str] = []

    def reacts(event):
        first_seen.append(event["type"])
        if event["type"] == "prediction":
            bus.emit("robot", state="paused")

    later_seen: list[str] = []
    bus.subscribe(reacts)
    bus.subscribe(lambda e: later_seen.append(e["type"]))
    bus.emit("prediction", target="Q1")
    assert first_seen == later_seen == published == ["prediction", "robot"]


def test_events_are_stamped_with_the_clock_time():
    clock = SimulatedClock()
    bus = EventBus(clock)
    clock.advance_to(1.25)
    assert bus.emit("area", area="N") == {"t": 1.25, "type": "area", "area": "N"}
