"""The typed event records and ``schemas/events.schema.json`` describe the same events.

The schema is the contract outside tools read; the records are what the code emits and
matches on. Each record type has exactly the fields the schema lists for its type, and
a field the schema requires has no default in the record (so emitting without it fails).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from reachflow.event_records import RECORDS, SummaryEvent, event_from_dict

SCHEMA = json.loads(
    (Path(__file__).resolve().parents[1] / "schemas" / "events.schema.json").read_text()
)


def _schema_of(type_name: str) -> dict:
    return SCHEMA["$defs"][type_name]


@pytest.mark.parametrize("type_name", sorted(set(RECORDS) - {SummaryEvent.TYPE}))
def test_a_record_has_the_fields_the_schema_gives_its_type(type_name: str):
    record = RECORDS[type_name]
    fields = {f.name: f for f in dataclasses.fields(record) if f.name != "t"}
    schema = _schema_of(type_name)
    assert set(fields) == set(schema["properties"])
    for name in schema.get("required", []):
        field = fields[name]
        assert field.default is dataclasses.MISSING, f"{type_name}.{name} is required"


def test_every_event_type_of_the_schema_has_a_record():
    types = {
        branch["if"]["properties"]["type"]["const"] for branch in SCHEMA["allOf"]
        if "if" in branch
    }
    assert types == set(RECORDS)


def test_a_line_of_an_event_log_round_trips_through_its_record():
    line = {"t": 2.5, "type": "robot", "state": "paused", "target": "qc1_in",
            "reason": "predicted reach to QC1", "motion": "in_to_qc1"}
    assert event_from_dict(line).as_dict() == line
    summary = {"t": 9.0, "type": "summary", "reaches": 3, "predictions": 2, "stops": 1}
    assert event_from_dict(summary).as_dict() == summary
