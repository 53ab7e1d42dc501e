"""schemas/events.schema.json: every event type, with valid and invalid examples.

Each invalid example is a valid one with exactly one thing changed, so a rejection can
only come from that change.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCHEMA_PATH = ROOT / "schemas" / "events.schema.json"


@pytest.fixture(scope="module")
def validator() -> jsonschema.Draft202012Validator:
    schema = json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


VALID: dict[str, list[dict[str, Any]]] = {
    "area": [
        {"t": 1.0, "type": "area", "area": "N", "left": None, "left_t": None},
        {"t": 2.0, "type": "area", "area": None, "left": "N", "left_t": 1.97},
        {"t": 3.0, "type": "area", "area": "QC1_in"},  # first entry: nothing left yet
    ],
    "motion": [{"t": 3.0, "type": "motion", "origin": "N", "target": "QC1_in", "learnt": True}],
    "prediction": [
        {"t": 2.5, "type": "prediction", "origin": "N", "target": "QC1_in",
         "scores": {"QC1_in": 0.93, "QC2_in": 0.07}},
        {"t": 2.6, "type": "prediction", "origin": None, "target": None, "scores": {}},
    ],
    "robot": [
        {"t": 0.0, "type": "robot", "state": "moving", "target": "qc1_in", "reason": ""},
        {"t": 2.5, "type": "robot", "state": "paused", "target": "qc1_in",
         "reason": "predicted reach to QC1_in"},
        {"t": 9.0, "type": "robot", "state": "lost", "target": None, "reason": "link lost"},
    ],
    "contact": [
        {"t": 4.0, "type": "contact", "distance_m": 0.04, "link": "wrist_3"},
        {"t": 4.5, "type": "contact", "distance_m": -0.02, "link": "forearm"},  # 2 cm deep
    ],
    "speed": [
        {"t": 3.0, "type": "speed", "scale": 0.35, "reason": "separation 0.71 m: speed 35 %"},
        {"t": 6.0, "type": "speed", "scale": 1.0, "reason": "separation 1.52 m: clear"},
    ],
    "summary": [
        {"t": 60.0, "type": "summary", "reaches": 12, "predictions": 30, "stops": 4},
        {"t": 60.0, "type": "summary", "reaches": 0, "predictions": 0, "stops": 0,
         "contacts": 1, "idle_s": 3.5, "tasks_completed": 2},
    ],
    "hand": [
        {"t": 0.033, "type": "hand", "position": [0.31, -0.02, 0.8], "confidence": 1.0},
        {"t": 0.067, "type": "hand", "position": None, "confidence": 0.0},
    ],
    "sensor": [{"t": 5.0, "type": "sensor", "status": "lost", "message": "no frames for 2 s"}],
    "warning": [{"t": 0.0, "type": "warning", "message": "areas N and M overlap"}],
}

DELETE = object()

# (event type, index into VALID, field, new value or DELETE)
INVALID: list[tuple[str, int, str, Any]] = [
    ("area", 0, "area", DELETE),
    ("area", 0, "area", 3),
    ("area", 0, "area", ""),
    ("area", 1, "left_t", DELETE),  # left an area but no time of its last sample
    ("area", 1, "left_t", None),
    ("area", 0, "left", 7),
    ("motion", 0, "origin", DELETE),
    ("motion", 0, "target", DELETE),
    ("motion", 0, "learnt", DELETE),
    ("motion", 0, "learnt", "yes"),
    ("motion", 0, "origin", None),  # a completed motion has both ends
    ("prediction", 0, "scores", DELETE),
    ("prediction", 0, "target", DELETE),
    ("prediction", 0, "origin", DELETE),
    ("prediction", 0, "scores", {"QC1_in": 1.5}),
    ("prediction", 0, "scores", {"QC1_in": -0.1}),
    ("prediction", 0, "scores", {"QC1_in": "high"}),
    ("prediction", 0, "scores", [0.9, 0.1]),
    ("prediction", 0, "target", 1),
    ("robot", 0, "state", "flying"),
    ("robot", 0, "state", DELETE),
    ("robot", 0, "target", DELETE),
    ("robot", 0, "reason", DELETE),
    ("robot", 0, "reason", None),
    ("contact", 0, "distance_m", "deep"),
    ("speed", 0, "scale", 0.0),
    ("speed", 0, "scale", 1.5),
    ("speed", 0, "scale", DELETE),
    ("speed", 0, "reason", DELETE),
    ("contact", 0, "distance_m", DELETE),
    ("contact", 0, "link", DELETE),
    ("summary", 0, "reaches", DELETE),
    ("summary", 0, "predictions", DELETE),
    ("summary", 0, "stops", DELETE),
    ("summary", 0, "stops", -1),
    ("summary", 0, "reaches", 1.5),
    ("hand", 0, "position", [0.3, 0.0]),
    ("hand", 0, "position", [0.3, 0.0, 0.8, 1.0]),
    ("hand", 0, "position", [0.3, "x", 0.8]),
    ("hand", 0, "position", DELETE),
    ("hand", 0, "confidence", DELETE),
    ("hand", 0, "confidence", 1.2),
    ("sensor", 0, "status", DELETE),
    ("sensor", 0, "message", DELETE),
    ("warning", 0, "message", DELETE),
    ("warning", 0, "message", ""),
    # Fields every event has, checked on one type each:
    ("area", 0, "t", DELETE),
    ("motion", 0, "t", "3.0"),
    ("robot", 0, "type", "teleport"),
    ("summary", 0, "type", DELETE),
]


def _mutated(event_type: str, index: int, field: str, value: Any) -> dict[str, Any]:
    event = copy.deepcopy(VALID[event_type][index])
    if value is DELETE:
        del event[field]
    else:
        event[field] = value
    return event


@pytest.mark.parametrize(
    "event", [e for events in VALID.values() for e in events], ids=lambda e: e["type"]
)
def test_valid_examples_pass(validator: jsonschema.Draft202012Validator, event: dict) -> None:
    errors = [e.message for e in validator.iter_errors(event)]
    assert errors == []


@pytest.mark.parametrize(
    ("event_type", "index", "field", "value"),
    INVALID,
    ids=[f"{t}-{f}-{'deleted' if v is DELETE else v!r}" for t, _, f, v in INVALID],
)
def test_invalid_examples_fail(
    validator: jsonschema.Draft202012Validator, event_type: str, index: int, field: str, value: Any
) -> None:
    assert not validator.is_valid(_mutated(event_type, index, field, value))


def test_every_type_has_valid_and_invalid_examples(
    validator: jsonschema.Draft202012Validator,
) -> None:
    types = set(validator.schema["properties"]["type"]["enum"])
    assert set(VALID) == types
    assert {t for t, *_ in INVALID} == types


def test_every_type_is_described_in_defs_with_its_own_branch(
    validator: jsonschema.Draft202012Validator,
) -> None:
    schema = validator.schema
    branches = {b["if"]["properties"]["type"]["const"]: b["then"]["$ref"] for b in schema["allOf"]}
    for event_type in schema["properties"]["type"]["enum"]:
        assert branches[event_type] == f"#/$defs/{event_type}"
        assert schema["$defs"][event_type]["description"]


def test_extra_fields_are_allowed_so_events_can_be_extended(
    validator: jsonschema.Draft202012Validator,
) -> None:
    for events in VALID.values():
        extended = {**events[0], "plugin_note": {"anything": [1, 2]}}
        assert validator.is_valid(extended)


def test_what_the_event_log_writes_validates(
    validator: jsonschema.Draft202012Validator,
) -> None:
    from reachflow.builtins.event_log import encode_event

    for events in VALID.values():
        for event in events:
            assert validator.is_valid(json.loads(encode_event(event)))
