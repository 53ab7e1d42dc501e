"""The event bus delivers one ordered stream, also for events emitted while delivering."""

from __future__ import annotations

import pytest

from reachflow.clock import SimulatedClock
from reachflow.event_records import AreaEvent, OtherEvent, PredictionEvent
from reachflow.events import EventBus


def test_events_emitted_by_a_subscriber_are_delivered_after_the_current_one_to_everyone():
    clock = SimulatedClock()
    published: list[str] = []
    bus = EventBus(clock, publish=lambda e: published.append(e["type"]))
    first_seen: list[str] = []

    def reacts(event):
        first_seen.append(event.type)
        if isinstance(event, PredictionEvent):
            bus.emit("robot", state="paused", target=None, reason="")

    later_seen: list[str] = []
    bus.subscribe(reacts)
    bus.subscribe(lambda e: later_seen.append(e.type))
    bus.emit("prediction", origin="N", target="Q1", scores={})
    assert first_seen == later_seen == published == ["prediction", "robot"]


def test_events_are_stamped_with_the_clock_time():
    clock = SimulatedClock()
    bus = EventBus(clock)
    clock.advance_to(1.25)
    event = bus.emit("area", area="N", left=None, left_t=None)
    assert event == {"t": 1.25, "type": "area", "area": "N", "left": None, "left_t": None}


def test_subscribers_get_typed_records_and_outputs_the_dict_emit_returns():
    bus_seen: list[object] = []
    published: list[dict] = []
    bus = EventBus(SimulatedClock(), publish=published.append)
    bus.subscribe(bus_seen.append, ("area",))
    returned = bus.emit("area", area="QC1", left="N", left_t=0.5)
    bus.emit("motion", origin="N", target="QC1", learnt=True)  # not an area: filtered out
    assert bus_seen == [AreaEvent(t=0.0, area="QC1", left="N", left_t=0.5)]
    assert published[0] is returned
    assert [e["type"] for e in published] == ["area", "motion"]


def test_a_misspelt_field_fails_where_it_is_emitted():
    bus = EventBus(SimulatedClock())
    with pytest.raises(TypeError, match="tagret"):
        bus.emit("prediction", origin="N", tagret="Q1", scores={})


def test_a_plugins_own_event_type_passes_through_unchanged():
    seen: list[object] = []
    bus = EventBus(SimulatedClock())
    bus.subscribe(seen.append)
    assert bus.emit("gripper", closed=True) == {"t": 0.0, "type": "gripper", "closed": True}
    assert seen == [OtherEvent(t=0.0, name="gripper", extra={"closed": True})]
