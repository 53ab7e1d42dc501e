"""The workcell JSON Schema: the core file composed with each component type's options.

The core schema (``schemas/workcell.schema.json``) knows every key reachflow itself reads
but only that a component block has a ``type``. Each component type brings an
``options_schema`` fragment; :func:`component_schema` turns it into the schema of one
block (``type`` fixed, the fragment's properties, the core's common options such as the
task's ``resume_after_s``, and no other keys), so a misspelt option is caught with its
line. :func:`composed_schema` puts every installed type into one schema for editors.
"""

from __future__ import annotations

import copy
import functools
import json
from pathlib import Path
from typing import Any

from reachflow.components import Component
from reachflow.host import PluginHost

SCHEMA_FILE = "workcell.schema.json"

COMPONENT_KEYS: dict[str, str] = {
    "sensor": "sensor",
    "pose_model": "pose_model",
    "robot": "robot",
    "task": "task",
}
"""Workcell keys holding one component, and the component kind each accepts."""
COMPONENT_LIST_KEYS: dict[str, str] = {"outputs": "output"}
"""Workcell keys holding a list of components, and their kind."""
PREDICTOR = "predictor"
"""The kind ``prediction.method`` names; its options are ``prediction.options``."""

_CONDITIONAL_KEYWORDS = ("allOf", "anyOf", "oneOf")
_BRANCH_KEYWORDS = ("then", "else")


def schema_path() -> Path:
    """Where the core schema lives: ``reachflow/schemas`` (a link to the checkout's
    ``schemas/`` folder, or the packaged copy)."""
    packaged = Path(__file__).resolve().parent.parent / "schemas" / SCHEMA_FILE
    if packaged.is_file():
        return packaged
    return Path(__file__).resolve().parents[2] / "schemas" / SCHEMA_FILE


@functools.lru_cache(maxsize=1)
def _core_schema_text() -> str:
    return schema_path().read_text(encoding="utf-8")


def core_schema() -> dict[str, Any]:
    """A fresh copy of the core workcell schema (callers may modify it)."""
    schema: dict[str, Any] = json.loads(_core_schema_text())
    return schema


def base_component_schema(core: dict[str, Any], kind: str) -> dict[str, Any]:
    """The core's schema for a component block of ``kind`` (common options included);
    for a predictor, the core's ``prediction.options``."""
    if kind == PREDICTOR:
        return core["properties"]["prediction"]["properties"]["options"]
    for key, key_kind in COMPONENT_KEYS.items():
        if key_kind == kind:
            return core["properties"][key]
    for key, key_kind in COMPONENT_LIST_KEYS.items():
        if key_kind == kind:
            return core["properties"][key]["items"]
    raise KeyError(kind)


def component_schema(
    kind: str,
    cls: type[Component],
    core: dict[str, Any] | None = None,
    *,
    check_common: bool = True,
) -> dict[str, Any]:
    """The schema of one ``{type: <cls.type_name>, ...options}`` block.

    The fragment's ``properties`` and ``required`` are merged with the core's common
    properties (which win: the core owns ``type`` and e.g. ``resume_after_s``); other
    keywords of the fragment (``allOf``, ``oneOf``, ``if``/``then``, ``$defs``) are kept.
    ``additionalProperties`` is false unless the fragment says otherwise, so unknown keys
    are errors. Properties a fragment names only inside ``allOf``/``oneOf``/``then``
    branches are declared too, so they do not count as unknown.

    ``check_common=False`` only allows the common properties (for a schema that checks
    them once already, next to this one).
    """
    core = core if core is not None else core_schema()
    base = base_component_schema(core, kind)
    fragment = copy.deepcopy(cls.options_schema) if isinstance(cls.options_schema, dict) else {}
    for keyword in ("$schema", "$id", "type", "title"):
        fragment.pop(keyword, None)
    own_properties = fragment.pop("properties", None) or {}
    own_required = fragment.pop("required", None) or []
    properties: dict[str, Any] = dict(own_properties)
    for name in _branch_property_names(fragment):
        properties.setdefault(name, True)
    for name, prop in base.get("properties", {}).items():
        properties[name] = copy.deepcopy(prop) if check_common else True
    required = [r for r in own_required if r != "type"]
    if kind != PREDICTOR:  # a predictor's type is prediction.method, beside its options
        properties["type"] = {
            "description": f"{kind.replace('_', ' ').capitalize()} type {cls.type_name!r}.",
            "const": cls.type_name,
        }
        required.insert(0, "type")
    description = base.get("description", "")
    if cls.description:
        description = f"{cls.type_name}: {cls.description}"
    schema: dict[str, Any] = {
        "description": description,
        "type": "object",
        "properties": properties,
        **({"required": required} if required else {}),
        **fragment,
    }
    schema.setdefault("additionalProperties", False)
    if "$defs" in schema or "definitions" in schema:
        # The fragment's own "#/$defs/..." references resolve against this embedded root.
        schema["$id"] = f"urn:reachflow:component:{kind}:{cls.type_name}"
    return schema


def options_schema_problem(kind: str, cls: type[Component]) -> str | None:
    """Why a component type's options schema cannot be used, or None when it is fine."""
    from jsonschema import Draft202012Validator
    from jsonschema.exceptions import SchemaError

    if not isinstance(cls.options_schema, dict):
        return f"options_schema is a {type(cls.options_schema).__name__}, not a JSON Schema object"
    try:
        Draft202012Validator.check_schema(component_schema(kind, cls))
    except SchemaError as exc:
        where = "/".join(str(p) for p in exc.absolute_path)
        return f"options_schema is not a valid JSON Schema{f' at {where}' if where else ''}: " + (
            exc.message
        )
    except Exception as exc:  # a plugin's schema must not take validation down
        return f"options_schema cannot be read: {type(exc).__name__}: {exc}"
    return None


def composed_schema(host: PluginHost) -> dict[str, Any]:
    """One schema for editors: each component key accepts any installed type, and the
    options of the type written are checked (``if type == X then X's schema``).

    Types whose options schema is broken are left out (``reachflow validate`` reports
    them when a workcell uses them).
    """
    schema = core_schema()
    schema["title"] = f"{schema['title']} (with installed plugins)"
    for key, kind in COMPONENT_KEYS.items():
        schema["properties"][key] = _choice_schema(kind, host, schema)
    for key, kind in COMPONENT_LIST_KEYS.items():
        schema["properties"][key]["items"] = _choice_schema(kind, host, schema)
    _add_predictors(schema, host)
    return schema


def _add_predictors(schema: dict[str, Any], host: PluginHost) -> None:
    """``prediction.method`` is one of the installed predictor types, and
    ``prediction.options`` are checked against the method written (``fused`` when none)."""
    prediction = schema["properties"]["prediction"]
    default = prediction["properties"]["method"].get("default")
    usable = _usable(PREDICTOR, host)
    if not usable:
        return
    prediction["properties"]["method"]["enum"] = [name for name, _ in usable]
    branches = []
    for name, cls in usable:
        condition: dict[str, Any] = {"properties": {"method": {"const": name}}}
        if name != default:  # without a method, only the default's branch applies
            condition["required"] = ["method"]
        options = component_schema(PREDICTOR, cls, schema)
        branches.append({"if": condition, "then": {"properties": {"options": options}}})
    prediction["allOf"] = branches


def _usable(kind: str, host: PluginHost) -> list[tuple[str, type[Component]]]:
    """Installed types of ``kind`` whose options schema can be used."""
    usable = []
    for name in host.type_names(kind):
        cls = host.component_type(kind, name)
        if cls is not None and options_schema_problem(kind, cls) is None:
            usable.append((name, cls))
    return usable


def _choice_schema(kind: str, host: PluginHost, core: dict[str, Any]) -> dict[str, Any]:
    base = copy.deepcopy(base_component_schema(core, kind))
    usable = _usable(kind, host)
    if not usable:
        return base
    base["properties"]["type"] = {
        **base["properties"]["type"],
        "enum": [name for name, _ in usable],
    }
    base["allOf"] = [
        {
            "if": {"properties": {"type": {"const": name}}, "required": ["type"]},
            "then": component_schema(kind, cls, core, check_common=False),
        }
        for name, cls in usable
    ]
    return base


def _branch_property_names(fragment: dict[str, Any]) -> list[str]:
    """Property names declared inside a fragment's combinators and if/then/else."""
    names: list[str] = []
    branches: list[Any] = []
    for keyword in _CONDITIONAL_KEYWORDS:
        branches.extend(fragment.get(keyword) or [])
    branches.extend(fragment.get(keyword) for keyword in _BRANCH_KEYWORDS)
    for branch in branches:
        if isinstance(branch, dict):
            names.extend((branch.get("properties") or {}).keys())
            names.extend(_branch_property_names(branch))
    return names
