"""One declaration of options: the schema, the typed values and the errors come from it."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, Literal

import jsonschema
import pytest

from reachflow.clock import SimulatedClock
from reachflow.components import Component, ComponentContext, ComponentError, Output
from reachflow.settings import Settings, SettingsError, option
from reachflow.workcell.model import ComponentConfig, Workcell


class Burst(Settings):
    fraction: float = option(0.05, minimum=0, exclusive_maximum=1, description="Share lost.")
    burst_s: tuple[float, float] = option((0.1, 0.6), minimum=0, description="Run length.")


class Demo(Settings):
    path: str = option(min_length=1, description="File to write.")
    hands: bool = option(False, description="Write hands too.")
    rate_hz: float | tuple[float, float] = option(
        (10.0, 30.0), exclusive_minimum=0, description="A rate or a range of rates."
    )
    mode: Literal["fov", "pinhole"] = option("fov", description="Projection.")
    channel: str | int = option(0, description="Channel.")
    dropout: Burst = option(Burst(), description="Dropouts.")
    codes: dict[str, int] | None = option(None, minimum=1, maximum=255, description="Codes.")
    in_state: str | None = option(None, key="in", description="In slot.")
    count: int = option(3, minimum=1, description="How many.")
    names: tuple[str, ...] | None = option(None, min_items=1, description="Names.")

    def problems(self) -> Iterator[str]:
        if self.hands and self.count > 5:
            yield "hands: not with more than 5"


def test_the_schema_is_derived_from_the_annotations_and_the_options():
    schema = Demo.json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    props = schema["properties"]
    assert schema["additionalProperties"] is False and schema["required"] == ["path"]
    assert props["path"] == {"type": "string", "minLength": 1, "description": "File to write."}
    assert props["hands"] == {"type": "boolean", "default": False,
                              "description": "Write hands too."}
    assert props["rate_hz"]["oneOf"] == [
        {"type": "number", "exclusiveMinimum": 0},
        {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0},
         "minItems": 2, "maxItems": 2},
    ]
    assert props["rate_hz"]["default"] == [10.0, 30.0]
    assert props["mode"]["enum"] == ["fov", "pinhole"]
    assert props["channel"]["type"] == ["string", "integer"]
    assert props["dropout"]["properties"]["fraction"]["exclusiveMaximum"] == 1
    assert props["dropout"]["additionalProperties"] is False
    assert props["codes"]["additionalProperties"] == {"type": "integer", "minimum": 1,
                                                      "maximum": 255}
    assert "default" not in props["codes"] and "in" in props and "in_state" not in props
    assert props["names"] == {"type": "array", "items": {"type": "string"}, "minItems": 1,
                              "description": "Names."}


def test_from_options_fills_defaults_and_types_the_values():
    settings = Demo.from_options(
        {"path": "a", "rate_hz": 20, "dropout": {"fraction": 0.1}, "in": "q", "names": ["x"]}
    )
    assert settings.rate_hz == 20.0 and isinstance(settings.rate_hz, float)
    assert settings.dropout == Burst(fraction=0.1, burst_s=(0.1, 0.6))
    assert settings.in_state == "q" and settings.names == ("x",)
    assert settings.codes is None and settings.count == 3
    assert Demo.from_options({"path": "a", "rate_hz": [1, 2]}).rate_hz == (1.0, 2.0)
    assert Demo.from_options({"path": "a", "count": 4.0}).count == 4


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({}, "missing required key 'path'"),
        ({"path": "a", "count": 0}, "count: 0 is too small; expected an integer >= 1"),
        ({"path": "a", "dropout": {"fractoin": 0.1}},
         "dropout.fractoin: unknown key 'fractoin'; did you mean 'fraction'?"),
        ({"path": "a", "hands": True, "count": 6}, "hands: not with more than 5"),
        ({"path": "a", "mode": "stereo"}, "mode: 'stereo' is not allowed"),
    ],
)
def test_from_options_refuses_what_the_declaration_refuses(options, message):
    with pytest.raises(SettingsError, match=message) as info:
        Demo.from_options(options)
    assert "\n" not in str(info.value)
    assert info.value.describe(("outputs", 0)).startswith("outputs[0]")


def test_an_option_needs_option_and_a_known_type():
    with pytest.raises(TypeError, match="declare it with option"):

        class Bare(Settings):
            speed: float = 0.5

    class Odd(Settings):
        thing: complex = option(1j, description="Not JSON.")

    with pytest.raises(TypeError, match="cannot be of type"):
        Odd.json_schema()


def context() -> ComponentContext:
    workcell = Workcell(path=None, name="t", sensor=ComponentConfig("x", {}, "sensor"), areas={})
    return ComponentContext(workcell, SimulatedClock(), lambda *a, **k: {}, "outputs[0]")


class DemoOutput(Output):
    type_name = "demo"

    class Settings(Settings):
        path: str = option(description="File.")
        hands: bool = option(False, description="Hands.")


class RawOutput(Output):
    type_name = "raw"
    options_schema = {"type": "object", "properties": {"rate": {"type": "number"}}}


def test_a_component_gets_its_options_schema_and_its_settings_from_the_declaration():
    assert DemoOutput.options_schema == DemoOutput.Settings.json_schema()
    out = DemoOutput({"path": "run.jsonl"}, context())
    assert out.settings == DemoOutput.Settings(path="run.jsonl", hands=False)
    assert not hasattr(out, "options")
    with pytest.raises(ComponentError, match="hands: 'yes' is a string"):
        DemoOutput({"path": "x", "hands": "yes"}, context())


def test_the_escape_hatch_a_raw_schema_gets_raw_options():
    assert RawOutput.raw_options and not DemoOutput.raw_options
    out = RawOutput({"rate": 3, "anything": [1]}, context())
    assert out.options == {"rate": 3, "anything": [1]}
    assert out.settings == Settings()


def test_settings_and_a_raw_schema_do_not_go_together():
    with pytest.raises(TypeError, match="not both"):

        class Both(Component):
            options_schema: dict[str, Any] = {"type": "object"}

            class Settings(Settings):
                speed: float = option(0.5, description="Speed.")
