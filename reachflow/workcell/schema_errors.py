"""Turn jsonschema errors into located diagnostics that say what was expected.

jsonschema's own messages (``-0.08 is less than or equal to the minimum of 0``) name
neither the key nor the unit, and for an unknown key they do not guess what was meant.
Here every error gets its node's line and column, a description of what the schema
expected (type, range, allowed values, the property's ``description``) and, for unknown
keys and enum values, a "did you mean".
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from typing import Any

from jsonschema.exceptions import ValidationError, best_match

from reachflow.workcell.errors import Diagnostic, KeyPath, did_you_mean, format_key_path
from reachflow.workcell.yaml_loader import Locations

_NOUNS = {
    "number": ("a number", "numbers"),
    "integer": ("an integer", "integers"),
    "string": ("a string", "strings"),
    "boolean": ("true or false", "booleans"),
    "array": ("a list", "lists"),
    "object": ("a mapping", "mappings"),
    "null": ("null", "nulls"),
}


def schema_diagnostics(
    errors: Iterable[ValidationError],
    locations: Locations,
    file: str,
    prefix: KeyPath = (),
) -> list[Diagnostic]:
    """One diagnostic per problem (duplicates removed), in file order.

    ``prefix`` is prepended to each error's path (for a component block validated on its
    own).
    """
    found: list[Diagnostic] = []
    for error in errors:
        for path, at_key, message in describe_error(error):
            full = (*prefix, *path)
            pos = locations.key(full) if at_key else locations.value(full)
            found.append(Diagnostic(file, pos.line, pos.col, format_key_path(full), message))
    unique = list(dict.fromkeys(found))
    unique.sort(key=Diagnostic.sort_key)
    return unique


def describe_error(error: ValidationError) -> list[tuple[KeyPath, bool, str]]:
    """(path, point at the key rather than the value, message) for one error; the
    messages of :func:`schema_diagnostics`, without a file (``reachflow.settings`` uses
    them for options given in code)."""
    path: KeyPath = tuple(error.absolute_path)
    keyword = error.validator
    schema = error.schema if isinstance(error.schema, dict) else {}
    value = error.instance

    if "propertyNames" in error.absolute_schema_path:
        # The instance is the offending key itself; the path is the mapping's.
        rule = schema.get("description") or f"a name matching {schema.get('pattern')}"
        message = f"{show(value)} is not a valid name; expected {_lower(_first_sentence(rule))}"
        return [((*path, str(value)), True, message)]
    if keyword == "additionalProperties":
        return _unknown_keys(path, schema, value)
    if keyword == "required":
        return _missing_keys(path, schema, value, error.validator_value)
    if keyword == "dependentRequired":
        return _missing_companions(path, value, error.validator_value)
    if keyword in ("oneOf", "anyOf") and error.context:
        return describe_error(best_match(error.context))
    expected = expectation(schema)
    tail = f"; expected {expected}" if expected else ""
    shown = show(value)
    if keyword == "type":
        if value is None:  # `key:` with nothing after it
            return [(path, False, f"the value is empty{tail}; give it one or remove the key")]
        return [(path, False, f"{shown} is {_kind_of(value)}{tail}")]
    if keyword in ("enum", "const"):
        allowed = schema.get("enum", [schema.get("const")])
        names = [a for a in allowed if isinstance(a, str)]
        hint = did_you_mean(value, names) if isinstance(value, str) else ""
        if hint:
            return [(path, False, f"{shown} is not allowed{hint} expected {expected}")]
        return [(path, False, f"{shown} is not allowed{tail}")]
    if keyword in ("minimum", "exclusiveMinimum"):
        return [(path, False, f"{shown} is too small{tail}")]
    if keyword in ("maximum", "exclusiveMaximum"):
        return [(path, False, f"{shown} is too large{tail}")]
    if keyword in ("minItems", "maxItems"):
        return [(path, False, f"{_count(value, 'item')}{tail}")]
    if keyword in ("minProperties", "maxProperties"):
        return [(path, False, f"{_count(value, 'entry', 'entries')}{tail}")]
    if keyword == "maxLength" and isinstance(value, str):
        limit = error.validator_value
        return [(path, False, f"{shown} is {len(value):,} characters long; at most {limit} "
                 f"are allowed: shorten it{tail}")]
    if keyword in ("minLength", "maxLength", "pattern"):
        return [(path, False, f"{shown} is not allowed here{tail}")]
    return [(path, False, f"{error.message}{tail}")]


def _unknown_keys(path: KeyPath, schema: dict[str, Any], value: Any) -> list[tuple]:
    allowed = list((schema.get("properties") or {}).keys())
    patterns = list((schema.get("patternProperties") or {}).keys())
    found = []
    for key in value if isinstance(value, dict) else []:
        if key in allowed or any(re.search(p, key) for p in patterns):
            continue
        hint = did_you_mean(key, allowed)
        separator = " " if hint else "; "
        listing = f"{separator}allowed keys: {', '.join(allowed)}" if allowed else ""
        extension = " (or an extension key starting with 'x-')" if "^x-" in patterns else ""
        found.append(((*path, key), True, f"unknown key '{key}'{hint}{listing}{extension}"))
    return found


def _missing_keys(path: KeyPath, schema: dict[str, Any], value: Any, required: Any) -> list[tuple]:
    found = []
    properties = schema.get("properties") or {}
    for name in required or []:
        if isinstance(value, dict) and name not in value:
            expected = expectation(properties.get(name) or {})
            tail = f": {expected}" if expected else ""
            found.append((path, True, f"missing required key '{name}'{tail}"))
    return found


def _missing_companions(path: KeyPath, value: Any, dependencies: Any) -> list[tuple]:
    """Keys that only make sense together (``fx`` needs ``fy``, ``cx``, ``cy``)."""
    found = []
    if not isinstance(value, dict) or not isinstance(dependencies, dict):
        return found
    for key, companions in dependencies.items():
        if key not in value:
            continue
        group = [k for k in dependencies if k == key or k in companions]
        for name in companions:
            if name not in value:
                found.append((path, True, (
                    f"missing key '{name}': {', '.join(group[:-1])} and {group[-1]} go "
                    "together; give all of them, or none"
                )))
    return found


def expectation(schema: Any) -> str:
    """What a (sub)schema accepts, in words: ``a number > 0 (radius of the cylinder, in
    metres)``, ``one of 'online', 'frozen'``, ``a list of 3 numbers``."""
    if not isinstance(schema, dict):
        return ""
    main = shape_text(schema)
    about = _first_sentence(schema.get("description", ""))
    if main and about:
        return f"{main} ({_lower(about)})"
    return main or _lower(about)


def shape_text(schema: dict[str, Any]) -> str:
    """What a schema accepts, without its description: ``a number > 0``, ``a list of 3
    numbers`` (the docs' options tables use it too, so they read like the errors)."""
    if "const" in schema:
        return f"exactly {show(schema['const'])}"
    if "enum" in schema:
        return "one of " + ", ".join(show(v) for v in schema["enum"])
    types = schema.get("type")
    types = [types] if isinstance(types, str) else list(types or [])
    if types == ["array"]:
        return _listshape_text(schema)
    if not types:
        return ""
    text = " or ".join(_NOUNS.get(t, (t, t))[0] for t in types)
    bounds = _bounds(schema)
    if bounds:
        text += " " + bounds
    if "pattern" in schema:
        text += f" matching {schema['pattern']}"
    if schema.get("minLength") == 1:
        text = "a non-empty string" if text == "a string" else text
    if "maxLength" in schema:
        text += f" of at most {schema['maxLength']} characters"
    return text


def _listshape_text(schema: dict[str, Any]) -> str:
    items = schema.get("items") if isinstance(schema.get("items"), dict) else {}
    item_type = items.get("type") if isinstance(items.get("type"), str) else None
    plural = _NOUNS.get(item_type, ("", "items"))[1] if item_type else "items"
    singular = _NOUNS.get(item_type, ("an item", ""))[0] if item_type else "an item"
    bounds = _bounds(items) if item_type in ("number", "integer") else ""
    low, high = schema.get("minItems"), schema.get("maxItems")
    if low is not None and low == high:
        text = f"a list of {low} {plural}" if low != 1 else f"a list of {singular}"
    elif low is not None and high is not None:
        text = f"a list of {low} to {high} {plural}"
    elif low == 1:
        text = f"a list of at least one {singular.split(' ', 1)[-1]}"
    elif low is not None:
        text = f"a list of at least {low} {plural}"
    elif high is not None:
        text = f"a list of at most {high} {plural}"
    else:
        text = f"a list of {plural}"
    return f"{text}, each {bounds}" if bounds else text


def _bounds(schema: dict[str, Any]) -> str:
    parts = []
    for keyword, symbol in (
        ("minimum", ">="),
        ("exclusiveMinimum", ">"),
        ("maximum", "<="),
        ("exclusiveMaximum", "<"),
    ):
        if keyword in schema:
            parts.append(f"{symbol} {show(schema[keyword])}")
    return " and ".join(parts)


def show(value: Any) -> str:
    """A value the way the user wrote it in YAML, shortened."""
    if isinstance(value, str):
        text = value if len(value) <= 40 else value[:37] + "..."
        return f"'{text}'"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int) and abs(value) >= 10**40:
        # str() of an int over 4300 digits raises; the bit length says the size anyway
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1:,} digits"
    if isinstance(value, int | float):
        return repr(value)
    text = json.dumps(value, ensure_ascii=False, default=str)
    return text if len(text) <= 40 else text[:37] + "..."


def _kind_of(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if value is None:
        return "null"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def _count(value: Any, noun: str, plural: str | None = None) -> str:
    n = len(value) if isinstance(value, list | dict) else 0
    word = noun if n == 1 else (plural or noun + "s")
    return f"has {n} {word}"


def _first_sentence(text: str) -> str:
    text = text.strip()
    match = re.match(r"(.+?[.!?])(\s|$)", text)
    sentence = match.group(1) if match else text
    return sentence.rstrip(".")


def _lower(text: str) -> str:
    """Lower-case the first letter unless the word is an acronym or a code name."""
    if len(text) > 1 and text[0].isupper() and text[1].islower():
        return text[0].lower() + text[1:]
    return text
