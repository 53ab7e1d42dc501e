"""The core schema file, composition with plugin fragments, and diagnostic formatting."""

from __future__ import annotations

from typing import Any

import pytest
from jsonschema import Draft202012Validator
from test_workcell_fakes import DATA, MINIMAL, make_host, write

from reachflow.components import Output, Source
from reachflow.host import PluginHost
from reachflow.workcell import composed_schema, validate_file
from reachflow.workcell.errors import Diagnostic, format_key_path
from reachflow.workcell.model import FORMAT_VERSION
from reachflow.workcell.schema import component_schema, core_schema, schema_path
from reachflow.workcell.yaml_loader import load_yaml_file


def _property_schemas(schema: Any, where: str = "") -> list[tuple[str, Any]]:
    """Every schema that describes a key or an entry a user writes."""
    found: list[tuple[str, Any]] = []
    if not isinstance(schema, dict):
        return found
    for name, sub in (schema.get("properties") or {}).items():
        found.append((f"{where}.{name}", sub))
        found.extend(_property_schemas(sub, f"{where}.{name}"))
    for pattern, sub in (schema.get("patternProperties") or {}).items():
        found.append((f"{where}[{pattern}]", sub))
    for keyword in ("additionalProperties", "items", "propertyNames"):
        sub = schema.get(keyword)
        if isinstance(sub, dict):
            found.append((f"{where}<{keyword}>", sub))
            found.extend(_property_schemas(sub, f"{where}<{keyword}>"))
    return found


def test_core_schema_is_a_valid_2020_12_schema_with_id_and_title() -> None:
    schema = core_schema()
    assert schema_path().name == "workcell.schema.json"
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert schema["$id"] and schema["title"]
    Draft202012Validator.check_schema(schema)
    assert schema["required"] == ["reachflow", "sensor", "areas"]
    assert schema["properties"]["reachflow"]["const"] == FORMAT_VERSION


def test_every_property_has_a_description() -> None:
    entries = _property_schemas(core_schema())
    assert len(entries) > 40
    # Item schemas of plain number lists ("center", "fov_deg") are described by their list.
    undescribed = [
        where for where, sub in entries
        if "description" not in sub and not where.endswith("<items>")
    ]
    assert undescribed == []


def test_the_core_schema_alone_accepts_the_example_bench() -> None:
    data = load_yaml_file(DATA / "qc-bench.yaml").data
    assert list(Draft202012Validator(core_schema()).iter_errors(data)) == []


def test_composed_schema_lists_installed_types_and_checks_their_options() -> None:
    schema = composed_schema(make_host())
    Draft202012Validator.check_schema(schema)
    sensor = schema["properties"]["sensor"]
    assert sensor["properties"]["type"]["enum"] == ["replay", "simulated-operator"]
    outputs = schema["properties"]["outputs"]["items"]
    assert outputs["properties"]["type"]["enum"] == ["event-log"]

    validator = Draft202012Validator(schema)
    data = load_yaml_file(DATA / "qc-bench.yaml").data
    assert list(validator.iter_errors(data)) == []

    data["robot"]["sped"] = 0.5  # an option fake-arm does not have
    data["outputs"][1]["type"] = "kafka"  # a type nobody installed
    data["task"]["resume_after_s"] = -1  # the core's task option, checked for any task
    bad = sorted(tuple(e.absolute_path) for e in validator.iter_errors(data))
    assert bad == [("outputs", 1, "type"), ("robot",), ("task", "resume_after_s")]


def test_a_kind_with_no_installed_types_keeps_the_core_block() -> None:
    bare = composed_schema(PluginHost())
    assert bare["properties"]["sensor"] == core_schema()["properties"]["sensor"]
    assert bare["properties"]["outputs"] == core_schema()["properties"]["outputs"]


class ChoiceSource(Source):
    """Options named only inside oneOf branches, and a $defs reference."""

    type_name = "choice"
    options_schema = {
        "type": "object",
        "$defs": {"path": {"type": "string", "minLength": 1}},
        "properties": {"realtime": {"type": "boolean", "description": "Pace."}},
        "oneOf": [
            {"properties": {"positions": {"$ref": "#/$defs/path"}}, "required": ["positions"]},
            {"properties": {"bag": {"$ref": "#/$defs/path"}}, "required": ["bag"]},
        ],
    }


def test_properties_declared_in_branches_are_not_unknown_keys() -> None:
    schema = component_schema("sensor", ChoiceSource)
    validator = Draft202012Validator(schema)
    assert list(validator.iter_errors({"type": "choice", "bag": "run.bag"})) == []
    assert not validator.is_valid({"type": "choice", "bag": ""})  # $defs reference followed
    assert not validator.is_valid({"type": "choice", "bag": "a", "positions": "b"})
    assert not validator.is_valid({"type": "choice", "bags": "a"})


def test_branch_options_are_located_in_a_real_file(tmp_path) -> None:
    host = make_host(ChoiceSource)
    ok = (
        "reachflow: 1\nsensor: {type: choice, bag: run.bag}\n"
        "areas: {N: {center: [0, 0, 0], radius: 1, height: 1}}\n"
    )
    assert validate_file(write(tmp_path, ok), host) == []
    bad = ok.replace("bag: run.bag", "bag: run.bag, realtme: true")
    (d,) = validate_file(write(tmp_path, bad), host)
    assert (d.line, d.col, d.key_path) == (2, 38, "sensor.realtme")
    assert "did you mean 'realtime'?" in d.message


class OpenOutput(Output):
    """A fragment that explicitly accepts any extra key."""

    type_name = "open"
    options_schema = {"type": "object", "additionalProperties": True}


def test_a_fragment_may_allow_extra_keys_on_purpose(tmp_path) -> None:
    host = make_host(OpenOutput)
    text = MINIMAL + "outputs: [{type: open, anything: 1}]\n"
    assert validate_file(write(tmp_path, text), host) == []


def test_composed_schema_leaves_out_a_type_with_a_broken_schema() -> None:
    class Broken(Source):
        type_name = "broken"
        options_schema = {"type": "object", "properties": {"rate": {"type": "nmber"}}}

    schema = composed_schema(make_host(Broken))
    assert "broken" not in schema["properties"]["sensor"]["properties"]["type"]["enum"]
    Draft202012Validator.check_schema(schema)


@pytest.mark.parametrize(
    ("path", "text"),
    [
        (("areas", "QC1_in", "radius"), "areas.QC1_in.radius"),
        (("outputs", 0, "path"), "outputs[0].path"),
        (("motions", "m", 1), "motions.m[1]"),
        ((), ""),
    ],
)
def test_key_paths_read_like_the_file(path, text) -> None:
    assert format_key_path(path) == text


def test_diagnostic_format() -> None:
    error = Diagnostic("qc.yaml", 14, 5, "areas.N.radius", "-1 is too small")
    assert error.format() == "qc.yaml:14:5: areas.N.radius: -1 is too small"
    warning = Diagnostic("qc.yaml", 3, 3, "areas.B", "overlaps 'A'", "warning")
    assert warning.format() == "qc.yaml:3:3: areas.B: warning: overlaps 'A'"
    whole_file = Diagnostic("qc.yaml", 1, 1, "", "the file is empty")
    assert whole_file.format() == "qc.yaml:1:1: the file is empty"
