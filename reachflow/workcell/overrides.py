"""``--set KEY=VALUE``: change one option of a workcell without copying the file.

An override is applied to the loaded data *before* validation, so a bad value is found
by the same checks as one written in the file, and its diagnostic names the ``--set``
argument instead of a line (``--set sensor.seed=abc: sensor.seed: expected an integer``).
The key is a dotted path (``robot.speed``, ``outputs[0].path``); missing mappings on the
way are created, so ``--set guard=distance`` adds a key the file does not have. The value
is one YAML value read with the safe loader (``3``, ``0.5``, ``true``, ``thesis``,
``[1, 2, 3]``, ``null``); plain data only, as in the file.
"""

from __future__ import annotations

import datetime
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

from reachflow.workcell.errors import Diagnostic, KeyPath, format_key_path

_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


class OverrideError(ValueError):
    """A ``--set`` argument that is not ``KEY=VALUE`` with a usable key and value."""


@dataclass(frozen=True)
class Override:
    """One ``--set`` argument, parsed."""

    arg: str
    """As the user wrote it, for messages: ``sensor.seed=3``."""
    path: KeyPath
    value: Any

    @property
    def origin(self) -> str:
        """Where a diagnostic about this value points instead of a file position."""
        return f"--set {self.arg}"


def parse_override(text: str) -> Override:
    """``KEY=VALUE`` -> :class:`Override`; :class:`OverrideError` says what is wrong."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise OverrideError(
            f"--set {text}: expected KEY=VALUE with a dotted key, e.g. --set sensor.seed=3"
        )
    path = _key_path(key, text)
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise OverrideError(f"--set {text}: the value is not YAML ({problem})") from None
    return Override(text, path, _plain(value))


def parse_overrides(texts: Iterable[str]) -> list[Override]:
    return [parse_override(text) for text in texts]


def _key_path(key: str, text: str) -> KeyPath:
    parts: list[str | int] = []
    for chunk in key.split("."):
        if not chunk:
            raise OverrideError(f"--set {text}: empty part in the key {key!r}")
        matched = 0
        for match in _PART.finditer(chunk):
            if match.start() != matched:
                break
            name, index = match.groups()
            parts.append(int(index) if index is not None else name)
            matched = match.end()
        if matched != len(chunk):
            raise OverrideError(
                f"--set {text}: cannot read the key {key!r} at {chunk!r}; write it as "
                "a.b.c, with [N] for a list item (outputs[0].path)"
            )
    if isinstance(parts[0], int):
        raise OverrideError(f"--set {text}: a key starts with a name, not a list index")
    return tuple(parts)


def _plain(value: Any) -> Any:
    """YAML dates stay the text they were (as in the file's loader)."""
    if isinstance(value, datetime.date | datetime.datetime):
        return value.isoformat()
    if isinstance(value, list):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def apply_overrides(data: dict[str, Any], overrides: Sequence[Override]) -> list[Diagnostic]:
    """Set each override in ``data`` (in order; a later one wins); problems reaching a
    key (a list where a mapping is needed, an index past the end) are diagnostics."""
    problems: list[Diagnostic] = []
    for override in overrides:
        message = _set(data, override.path, override.value)
        if message is not None:
            problems.append(
                Diagnostic("", 0, 0, format_key_path(override.path), message,
                           origin=override.origin)
            )
    return problems


def _set(data: dict[str, Any], path: KeyPath, value: Any) -> str | None:
    node: Any = data
    for depth, part in enumerate(path[:-1]):
        nxt = path[depth + 1]
        child = _child(node, part)
        if child is _MISSING:
            if isinstance(part, int):
                return f"{format_key_path(path[:depth + 1])}: no such list item"
            child = [] if isinstance(nxt, int) else {}
            node[part] = child
        if not isinstance(child, dict | list):
            return (f"{format_key_path(path[:depth + 1])} is {child!r}, not a mapping or "
                    "list: cannot set a key inside it")
        node = child
    last = path[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            return "no such list item (an override replaces an item, it does not add one)"
        node[last] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        return "its parent is a list: give an index, e.g. outputs[0].path"
    return None


_MISSING = object()


def _child(node: Any, part: str | int) -> Any:
    if isinstance(node, dict) and isinstance(part, str):
        return node.get(part, _MISSING)
    if isinstance(node, list) and isinstance(part, int):
        return node[part] if part < len(node) else _MISSING
    return _MISSING


def relocate(diagnostics: Sequence[Diagnostic], overrides: Sequence[Override]) -> list[Diagnostic]:
    """Diagnostics about an overridden value (or inside it) point at its ``--set``."""
    if not overrides:
        return list(diagnostics)
    keys = [(format_key_path(o.path), o) for o in reversed(overrides)]  # the last one won
    result = []
    for diagnostic in diagnostics:
        for key, override in keys:
            path = diagnostic.key_path
            if path == key or path.startswith((f"{key}.", f"{key}[")):
                diagnostic = diagnostic.with_origin(override.origin)
                break
        result.append(diagnostic)
    return result
