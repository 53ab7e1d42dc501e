"""Options tables for the docs, generated from the ``Settings`` declarations.

A table of options written by hand is a copy of the declaration that nothing checks, so
the docs mark where each table goes and what it lists::

    <!-- options: robot ur-rtde -->
    | option | type | default | meaning |
    ...
    <!-- /options -->

``<!-- options: KIND TYPE [OPTION] -->`` names an installed component type (``predictor
fused``, ``sensor replay``) and, for the options of a nested mapping, the option that
holds it (``sensor pybullet-operator camera``). :func:`render_tables` rewrites every
marked table from the declaration; ``tools/options_tables.py`` writes the result back
and ``tests/test_docs_options.py`` fails while a table differs from it.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from reachflow.host import PluginHost
from reachflow.settings import OptionField, Settings, nested_settings, plain

MARKER = re.compile(
    r"(?P<open><!-- options: (?P<what>[^>]*?) -->\n)(?P<table>.*?)(?P<close><!-- /options -->)",
    re.DOTALL,
)
HEADER = "| option | type | default | meaning |\n|---|---|---|---|\n"
DOC_FILES = ("docs/*.md", "plugins/*/README.md")
"""Where options tables may be marked, relative to the checkout."""
_NUMBER_WORDS = {"integer": "integers", "number": "numbers", "string": "strings",
                 "boolean": "booleans", "object": "mappings"}
_ENUM_LISTED = 6
"""Name the values of an enum up to this many; beyond, say how many there are."""


def options_table(settings: type[Settings]) -> str:
    """The markdown table of ``settings``: option, type, default, meaning."""
    schema = settings.json_schema()["properties"]
    rows = [_row(f, schema[f.key]) for f in settings.fields()]
    return HEADER + "".join(rows)


def render_tables(text: str, host: PluginHost) -> str:
    """``text`` with every marked options table generated anew.

    :raises LookupError: a marker names a type or option that is not installed.
    """

    def table(match: re.Match[str]) -> str:
        settings = marked_settings(match.group("what"), host)
        return match.group("open") + options_table(settings) + match.group("close")

    return MARKER.sub(table, text)


def doc_files(root: Path) -> list[Path]:
    """The docs of the checkout at ``root`` that may hold marked tables."""
    return sorted(path for pattern in DOC_FILES for path in root.glob(pattern))


def marked_settings(what: str, host: PluginHost) -> type[Settings]:
    """The declaration a marker's ``KIND TYPE [OPTION]`` names."""
    kind, type_name, *nested = what.split()
    cls = host.component_type(kind, type_name)
    if cls is None:
        raise LookupError(f"options table for {kind} {type_name!r}: no such type installed")
    settings: type[Settings] = cls.Settings
    for key in nested:
        found = next((f for f in settings.fields() if f.key == key), None)
        inner = next(nested_settings(found.hint), None) if found is not None else None
        if inner is None:
            raise LookupError(f"options table for {what!r}: {key!r} holds no nested options")
        settings = inner
    return settings


def _row(f: OptionField, schema: dict[str, Any]) -> str:
    cells = [f"`{f.key}`", type_text(schema), _default_text(f), _cell(f.spec.description)]
    return "| " + " | ".join(cells) + " |\n"


def _default_text(f: OptionField) -> str:
    if f.spec.default_text is not None:
        return f.spec.default_text
    if f.required:
        return "required"
    if f.default is None:
        return "–"
    return f"`{flow(plain(f.default))}`"


def flow(value: Any) -> str:
    """A value as YAML flow style: ``{fraction: 0.05, burst_s: [0.1, 0.6]}``."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(flow(v) for v in value) + "]"
    if isinstance(value, str):
        return value
    return json.dumps(value)


def type_text(schema: dict[str, Any]) -> str:
    """What a property's schema accepts, short: ``number 0.01–1``, ``list of 3 numbers``."""
    if "enum" in schema:
        values = schema["enum"]
        if len(values) <= _ENUM_LISTED:
            return ", ".join(f"`{flow(v)}`" for v in values)
        return f"one of {len(values)} values"
    if "oneOf" in schema:
        return " or ".join(type_text(s) for s in schema["oneOf"])
    kinds = schema.get("type")
    if isinstance(kinds, list):
        return " or ".join(type_text({**schema, "type": k}) for k in kinds)
    if kinds == "array":
        return _list_text(schema)
    if kinds == "object":
        values = schema.get("additionalProperties")
        if isinstance(values, dict) and values.get("type") in _NUMBER_WORDS:
            bounds = _bounds_text(values)
            return f"mapping to {_NUMBER_WORDS[values['type']]}" + (f" {bounds}" if bounds else "")
        return "mapping"
    if kinds == "boolean":
        return "bool"
    if kinds in ("integer", "number"):
        bounds = _bounds_text(schema)
        return f"{kinds} {bounds}" if bounds else kinds
    return kinds or "any"


def _list_text(schema: dict[str, Any]) -> str:
    items = schema.get("items") or {}
    low, high = schema.get("minItems"), schema.get("maxItems")
    if low is not None and low == high:
        count = f"{low} "
    elif low is not None and high is not None:
        count = f"{low}–{high} "
    elif low is not None:
        count = f"≥ {low} "
    elif high is not None:
        count = f"≤ {high} "
    else:
        count = ""
    if "enum" in items:
        return f"list of {count}names"
    noun = _NUMBER_WORDS.get(items.get("type"), "items")
    bounds = _bounds_text(items) if items.get("type") in ("integer", "number") else ""
    return f"list of {count}{noun}" + (f" {bounds}" if bounds else "")


def _bounds_text(schema: dict[str, Any]) -> str:
    low, high = schema.get("minimum"), schema.get("maximum")
    if low is not None and high is not None:
        return f"{flow(low)}–{flow(high)}"
    parts = []
    for keyword, symbol in (("minimum", "≥"), ("exclusiveMinimum", ">"),
                            ("maximum", "≤"), ("exclusiveMaximum", "<")):
        if keyword in schema:
            parts.append(f"{symbol} {flow(schema[keyword])}")
    return ", ".join(parts)


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")
