"""Options tables for the docs, generated from the ``Settings`` declarations.

A table of options written by hand is a copy of the declaration that nothing checks, so
the docs mark where each table goes and what it lists::

    <!-- options: robot ur-rtde -->
    | option | type | default | meaning |
    ...
    <!-- /options -->

``<!-- options: KIND TYPE [OPTION] -->`` names an installed component type (``predictor
fused``, ``sensor replay``) and, for the options of a nested mapping, the option that
holds it (``sensor pybullet-operator camera``); ``core SECTION`` names a section the
core reads itself (``core guard``, ``core tracking``). :func:`render_tables` rewrites every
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
from reachflow.workcell.schema_errors import shape_text

MARKER = re.compile(
    r"(?P<open><!-- options: (?P<what>[^>]*?) -->\n)(?P<table>.*?)(?P<close><!-- /options -->)",
    re.DOTALL,
)
HEADER = "| option | type | default | meaning |\n|---|---|---|---|\n"
DOC_FILES = ("docs/*.md", "plugins/*/README.md")
"""Where options tables may be marked, relative to the checkout."""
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
    if kind == "core":
        return _core_section(type_name)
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


def _core_section(name: str) -> type[Settings]:
    from reachflow.separation import SeparationSettings
    from reachflow.workcell.model import ReactionConfig, TrackingConfig

    sections: dict[str, type[Settings]] = {
        "guard": SeparationSettings, "reactions": ReactionConfig, "tracking": TrackingConfig,
    }
    if name not in sections:
        raise LookupError(f"options table for core {name!r}: the core sections are "
                          f"{', '.join(sections)}")
    return sections[name]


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
    """What a property's schema accepts, in the validator's words (``a number > 0``),
    with a long enum only counted."""
    if len(schema.get("enum", ())) > _ENUM_LISTED:
        return f"one of {len(schema['enum'])} values"
    if "oneOf" in schema:
        return " or ".join(type_text(s) for s in schema["oneOf"])
    return shape_text(schema) or "any"


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")
