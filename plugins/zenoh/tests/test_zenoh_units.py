"""The wire format and the monitor's state, without a network."""

from __future__ import annotations

import json

import pytest
from reachflow_zenoh.monitor.state import MAX_EVENT_BYTES, MonitorState
from reachflow_zenoh.output import key_chunk_problem
from reachflow_zenoh.wire import (
    MAX_MESSAGE_BYTES,
    EndOfStream,
    Malformed,
    WireSample,
    decode,
    encode_end,
    encode_sample,
)

from reachflow.api import HandSample


def test_a_sample_and_the_end_marker_survive_the_wire() -> None:
    sample = HandSample(1.25, (0.1, -0.2, 0.8), 0.9)
    decoded = decode(encode_sample(sample, 7, "simulated"))
    assert decoded == WireSample(sample, 7, "simulated")
    lost = decode(encode_sample(HandSample(2.0, None, 0.0), 8, "wall"))
    assert isinstance(lost, WireSample) and lost.sample.position is None
    assert json.loads(encode_sample(sample, 7, "wall"))["position"] == [0.1, -0.2, 0.8]
    assert decode(encode_end(3.0, 9, "simulated", "data ended")) == EndOfStream(
        3.0, 9, "simulated", "data ended"
    )


@pytest.mark.parametrize(
    "payload",
    [b"nope", b"[]", b'{"t": "1"}', b'{"t": 1, "position": [1, 2]}', b'{"t": NaN}',
     b'{"t": 1, "clock": "sundial"}', b'{"t": 1, "seq": 1.5}', b'{"t": true}',
     b" " * (MAX_MESSAGE_BYTES + 1)],
)
def test_anything_else_is_malformed(payload: bytes) -> None:
    with pytest.raises(Malformed):
        decode(payload)


def test_workcell_names_that_cannot_be_a_key_chunk() -> None:
    assert key_chunk_problem("qc-bench") is None
    assert key_chunk_problem("a/b") is not None
    assert key_chunk_problem("a*") is not None and key_chunk_problem("a b") is not None


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def put(state: MonitorState, name: str, event: dict) -> str | None:
    return state.ingest(f"reachflow/{name}/events/{event['type']}", json.dumps(event).encode())


def test_the_state_follows_a_workcell_and_marks_it_stale() -> None:
    clock = FakeClock()
    state = MonitorState(stale_s=5.0, clock=clock)
    put(state, "a", {"t": 1.0, "type": "area", "area": "N", "left": None, "left_t": None})
    put(state, "a", {"t": 1.5, "type": "prediction", "origin": "N", "target": "QC1",
                     "scores": {"QC1": 0.9, "QC2": 0.1}, "eta_s": 0.4})
    put(state, "a", {"t": 1.6, "type": "robot", "state": "paused", "target": "qc1_in",
                     "reason": "predicted reach to QC1", "motion": "in_to_qc1"})
    put(state, "a", {"t": 2.0, "type": "hand", "position": [0.5, 0.1, 0.8], "confidence": 1})
    card = state.snapshot()["workcells"]["a"]
    assert card["area"] == "N" and card["prediction"]["target"] == "QC1"
    assert card["robot"]["state"] == "paused" and card["robot"]["stops"] == 1
    assert card["robot"]["hold_reason"] == "predicted reach to QC1"
    assert card["last_event_t"] == 2.0 and card["summary"] is None and not card["stale"]
    clock.now = 6.0
    assert state.snapshot()["workcells"]["a"]["stale"] and state.stale_names() == {"a"}
    put(state, "a", {"t": 3.0, "type": "summary", "stops": 1})
    card = state.snapshot()["workcells"]["a"]
    assert card["summary"] == {"stops": 1} and not card["stale"]  # ended, not stale


def test_bad_messages_change_nothing_and_are_counted() -> None:
    state = MonitorState()
    assert state.ingest("reachflow/a/events/robot", b"{") is None
    assert state.ingest("reachflow/a/events/robot", b'{"type": "area", "t": 1}') is None
    assert state.ingest("reachflow/a/events/robot", b'{"type": "robot", "t": "x"}') is None
    assert state.ingest("reachflow/a/areas", b'{"areas": {"N": {"center": [1]}}}') is None
    assert state.ingest("reachflow/a/events/robot", b" " * (MAX_EVENT_BYTES + 1)) is None
    assert state.counters() == {"accepted": 0, "malformed": 4, "oversized": 1, "workcells": 0}
    assert state.snapshot() == {"workcells": {}}
