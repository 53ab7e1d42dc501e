"""The output on a real python-can ``virtual`` bus, decoded by a second node."""

from __future__ import annotations

import time
from collections.abc import Callable
from itertools import pairwise
from pathlib import Path

import can
import pytest
from can_testing import EVENT_ID, STATE_ID, BusFault, Harness, receive, receive_for
from reachflow_can.frames import DEFAULT_EVENT_LAYOUT, DEFAULT_STATE_LAYOUT, Layout

from reachflow.components import ComponentError

EVENT = Layout(DEFAULT_EVENT_LAYOUT)
STATE = Layout(DEFAULT_STATE_LAYOUT)
PAUSE, RESUME, STANDSTILL, END = 1, 2, 5, 6
MOVING, STOPPING, PAUSED = 1, 2, 3
RUNNING = 0x01

Make = Callable[..., Harness]


def events_in(frames: list[can.Message]) -> list[dict[str, int]]:
    decoded = [EVENT.decode(m.data) for m in frames if m.arbitration_id == EVENT_ID]
    assert None not in decoded, "an event frame failed its checksum"
    return decoded  # type: ignore[return-value]


def states_in(frames: list[can.Message]) -> list[dict[str, int]]:
    decoded = [STATE.decode(m.data) for m in frames if m.arbitration_id == STATE_ID]
    assert None not in decoded, "a state frame failed its checksum"
    return decoded  # type: ignore[return-value]


def test_a_pause_sends_repeat_event_frames_spaced_on_the_run_clock(
    harness: Make, receiver: can.BusABC
) -> None:
    h = harness(repeat=3, repeat_gap_s=0.01, period_s=1.0).start()
    h.robot("moving")
    receive(receiver)  # the first state frame
    h.robot("stopping")
    first = events_in(receive(receiver))
    assert len(first) == 1, "only the first copy goes out before the clock moves"
    h.clock.advance_to(0.015)
    second = events_in(receive(receiver))
    h.clock.advance_to(0.05)
    third = events_in(receive(receiver))
    copies = first + second + third
    assert [c["copy"] for c in copies] == [0, 1, 2]
    for c in copies:
        assert c["event"] == PAUSE and c["state"] == STOPPING
        assert c["target"] == 2  # q1, the second joint state
        assert c["counter"] == 1  # the first event of the run; copies share it
        assert c["flags"] & RUNNING
    assert h.output.event_frames_sent == 3
    assert h.warnings() == []


def test_standstill_and_resume_are_announced_too(harness: Make, receiver: can.BusABC) -> None:
    h = harness(repeat=2, repeat_gap_s=0, period_s=1.0).start()
    for state in ("moving", "stopping", "paused", "paused", "moving"):
        h.robot(state)
    events = events_in(receive(receiver))
    # stopping: pause; paused: standstill; paused again (new reason): nothing; moving: resume.
    assert [(e["event"], e["state"], e["counter"], e["copy"]) for e in events] == [
        (PAUSE, STOPPING, 1, 0), (PAUSE, STOPPING, 1, 1),
        (STANDSTILL, PAUSED, 2, 0), (STANDSTILL, PAUSED, 2, 1),
        (RESUME, MOVING, 3, 0), (RESUME, MOVING, 3, 1),
    ]


def test_state_frames_arrive_periodically_with_a_rolling_counter(
    harness: Make, receiver: can.BusABC
) -> None:
    h = harness(period_s=0.01).start()
    frames = receive_for(receiver, 0.25)
    states = states_in(frames)
    assert len(states) >= 8, f"only {len(states)} state frames in 0.25 s at 10 ms"
    counters = [s["counter"] for s in states]
    assert counters[0] == 0
    assert all(b == (a + 1) % 256 for a, b in pairwise(counters))
    assert all(s["state"] == 0xFF for s in states)  # no robot event yet: unknown
    assert all(m.dlc == 8 and not m.is_extended_id for m in frames)
    h.output.close()


def test_state_changes_show_in_the_next_cyclic_frames(harness: Make, receiver: can.BusABC) -> None:
    h = harness(period_s=0.01).start()
    receive_for(receiver, 0.05)
    h.robot("moving", target="q2")
    h.send("prediction", origin="N", target="Q2", scores={"Q2": 0.95})
    h.robot("stopping", target="q2")
    frames = [m for m in receive_for(receiver, 0.1) if m.arbitration_id == STATE_ID]
    states = states_in(frames)
    assert len(states) >= 3
    latest = states[-1]
    assert latest["state"] == STOPPING
    assert latest["area"] == 3 and latest["target"] == 3  # Q2 and q2
    assert latest["flags"] & 0x04, "predicted Q2 while heading into Q2: conflict flag"
    assert latest["event"] == PAUSE and latest["event_counter"] == 1
    counters = [s["counter"] for s in states]
    assert all(b == (a + 1) % 256 for a, b in pairwise(counters)), (
        "modify_data must not restart the counter"
    )


def test_extended_ids_are_honoured(harness: Make, receiver: can.BusABC) -> None:
    h = harness(extended_id=True, event_id=0x18FF5001, state_id=0x18FF5002, period_s=1.0)
    h.start()
    h.robot("moving")
    h.robot("paused")
    frames = receive(receiver)
    ids = {(m.arbitration_id, m.is_extended_id) for m in frames}
    assert ids == {(0x18FF5001, True), (0x18FF5002, True)}


def test_at_run_end_the_last_frames_say_so_and_the_cyclic_frames_stop(
    harness: Make, receiver: can.BusABC
) -> None:
    h = harness(period_s=0.01, repeat=3, repeat_gap_s=0.5).start()
    h.robot("moving")
    h.robot("stopping")  # two copies still pending on the clock at the end
    h.output.reachflow_run_end(summary={"t": 0.0, "type": "summary"})
    frames = receive(receiver)
    events = events_in(frames)
    assert [(e["event"], e["copy"]) for e in events] == [
        (PAUSE, 0), (PAUSE, 1), (PAUSE, 2), (END, 0), (END, 1), (END, 2)
    ], "pending copies go out before the end"
    assert not events[-1]["flags"] & RUNNING
    last_state = states_in(frames)[-1]
    assert last_state["event"] == END and not last_state["flags"] & RUNNING
    assert receive_for(receiver, 0.1) == [], "no frame after the end: receivers see stale"
    h.output.stop()  # also called by the run; nothing more is sent
    assert receive_for(receiver, 0.03) == []


def test_an_error_ending_the_run_also_stops_the_cyclic_frames(
    harness: Make, receiver: can.BusABC
) -> None:
    h = harness(period_s=0.01).start()
    h.robot("moving")
    h.output.stop()  # the run calls only stop() after an error
    events = events_in(receive(receiver))
    assert events[-1]["event"] == END
    assert receive_for(receiver, 0.08) == []


def test_a_misspelt_interface_is_an_error_with_a_suggestion(harness: Make) -> None:
    h = harness(interface="socketcna")
    with pytest.raises(ComponentError, match="did you mean 'socketcan'"):
        h.output.open()


def test_a_bus_that_cannot_open_warns_once_and_the_run_goes_on(
    tmp_path: Path, harness: Make
) -> None:
    # socketcan with a device no machine has: fails at open (no such device, or no
    # CAN support in the kernel); nothing is ever sent.
    h = harness(interface="socketcan", channel="rfnocan9", reconnect_s=0.5).start()
    warnings = h.warnings()
    assert len(warnings) == 1
    assert warnings[0].startswith("outputs[0]: cannot open CAN bus socketcan rfnocan9")
    assert "retrying every 0.5 s" in warnings[0]
    for state in ("moving", "stopping", "paused", "moving"):
        h.robot(state)  # no exception
    h.clock.advance_to(2.0)  # three more failed attempts: still one warning
    assert len(h.warnings()) == 1
    h.output.reachflow_run_end(summary={"t": 2.0, "type": "summary"})
    h.output.stop()


def test_a_later_reconnect_succeeds_and_carries_the_current_state(
    harness: Make, receiver: can.BusABC, monkeypatch: pytest.MonkeyPatch
) -> None:
    real_bus = can.Bus
    attempts: list[int] = []

    def unplugged_twice(*args, **kwargs):  # type: ignore[no-untyped-def]
        attempts.append(1)
        if len(attempts) <= 2:
            raise can.CanInitializationError("adapter unplugged")
        return real_bus(*args, **kwargs)

    monkeypatch.setattr(can, "Bus", unplugged_twice)
    h = harness(period_s=0.01, reconnect_s=1.0).start()
    assert len(h.warnings()) == 1 and "adapter unplugged" in h.warnings()[0]
    h.robot("moving")
    h.robot("stopping")
    h.clock.advance_to(1.0)  # second attempt fails
    assert receive(receiver) == [] and len(h.warnings()) == 1
    h.clock.advance_to(2.0)  # third attempt: the real virtual bus
    assert len(attempts) == 3
    assert len(h.warnings()) == 2 and "is back" in h.warnings()[1]
    states = states_in(receive_for(receiver, 0.06))
    assert states, "state frames flow after the reconnect"
    assert states[0]["state"] == STOPPING
    assert states[0]["event"] == PAUSE and states[0]["event_counter"] == 1
    h.robot("moving")  # event frames are sent again
    h.clock.advance_to(2.1)  # the two later copies are due 10 and 20 ms after the first
    assert [e["event"] for e in events_in(receive_for(receiver, 0.05))] == [RESUME] * 3


def test_send_failures_are_reported_once_then_the_bus_is_reopened(
    harness: Make, receiver: can.BusABC, monkeypatch: pytest.MonkeyPatch
) -> None:
    fault = BusFault("bus-off").install(monkeypatch)
    h = harness(period_s=0.01, reconnect_s=0.5).start()
    h.robot("moving")
    receive_for(receiver, 0.03)
    fault.on = True
    h.robot("stopping")  # the event frame fails: reported, bus closed
    time.sleep(0.03)
    h.robot("paused")
    h.clock.advance_to(0.2)  # health checks while down: nothing new
    warnings = h.warnings()
    assert len(warnings) == 1 and "bus-off" in warnings[0]
    receive(receiver)
    fault.on = False
    h.clock.advance_to(0.6)
    assert len(h.warnings()) == 2 and "is back" in h.warnings()[1]
    states = states_in(receive_for(receiver, 0.05))
    assert states and states[-1]["state"] == PAUSED


def test_a_cyclic_task_that_dies_is_noticed_by_the_health_check(
    harness: Make, receiver: can.BusABC, monkeypatch: pytest.MonkeyPatch
) -> None:
    fault = BusFault("controller in bus-off").install(monkeypatch)
    h = harness(period_s=0.01, reconnect_s=5.0).start()
    receive_for(receiver, 0.03)
    fault.on = True
    time.sleep(0.05)  # the cyclic thread fails on its next frame and stops quietly
    assert h.warnings() == [], "nothing is published from python-can's thread"
    deadline, now = time.monotonic() + 2.0, 0.0
    while not h.warnings() and time.monotonic() < deadline:
        now += 0.01  # the health check runs every period on the run's clock
        h.clock.advance_to(now)
        time.sleep(0.005)
    warnings = h.warnings()
    assert len(warnings) == 1 and "controller in bus-off" in warnings[0]
    assert now <= 0.1, "noticed within a few periods of run time"


def test_a_no_predict_run_clears_the_acting_flag(harness: Make, receiver: can.BusABC) -> None:
    h = harness(period_s=1.0)
    h.output.open()
    h.output.start()
    h.output.reachflow_run_start(options={"predict": False})
    h.robot("moving")
    h.robot("stopping")
    (pause,) = [e for e in events_in(receive(receiver)) if e["copy"] == 0]
    assert pause["flags"] & 0x01 and not pause["flags"] & 0x02
