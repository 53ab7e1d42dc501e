"""Write one joint state into a workcell file without disturbing anything else in it.

The file is parsed with ruamel.yaml's round-trip loader, which keeps every key's line
and column. The new value is then spliced into the original text at that place, so
comments, blank lines, alignment (``home:   [...]``) and quoting elsewhere stay byte for
byte; ruamel's own dump would normalise those. The result is parsed again and compared
with what was intended; if the layout was too unusual for a splice (a flow-style
``joint_states: {...}``, say), ruamel's round-trip dump is used instead, which still
keeps the comments.

Only plain data is read: ruamel's round-trip constructor builds no Python objects from
tags, and nothing here executes anything from the file.
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from reachflow.api import YamlEditError as NotEditableInPlace
from reachflow.api import atomic_write, replace_numbers

NAME_PATTERN = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
MAX_FILE_BYTES = 1 << 20


class YamlEditError(Exception):
    """The file cannot be edited; the message is one line naming file and line."""


def format_radians(value: float) -> str:
    """``0.9`` -> ``0.9``; ``-1.570796`` -> ``-1.5708``; never ``-0.0``."""
    text = f"{round(float(value), 4):.4f}".rstrip("0")
    if text.endswith("."):
        text += "0"
    return "0.0" if text == "-0.0" else text


def flow_list(values: Sequence[float]) -> str:
    return "[" + ", ".join(format_radians(v) for v in values) + "]"


def _yaml() -> Any:
    from ruamel.yaml import YAML

    yaml = YAML(typ="rt")
    yaml.preserve_quotes = True
    yaml.width = 4096
    return yaml


def load_round_trip(text: str, file: str) -> Any:
    from ruamel.yaml.error import MarkedYAMLError, YAMLError

    try:
        return _yaml().load(text)
    except MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{file}:{mark.line + 1}:{mark.column + 1}" if mark else file
        raise YamlEditError(f"{where}: {exc.problem or exc.context}") from None
    except YAMLError as exc:
        raise YamlEditError(f"{file}: {' '.join(str(exc).split())}") from None


def plain(node: Any) -> Any:
    """Round-trip containers to plain dicts, lists and scalars, for comparison."""
    if isinstance(node, dict):
        return {str(k): plain(v) for k, v in node.items()}
    if isinstance(node, list):
        return [plain(v) for v in node]
    if isinstance(node, float):
        return float(node)
    if isinstance(node, bool | int):
        return node
    return node if node is None else str(node)


def set_joint_state(text: str, name: str, values: Sequence[float], file: str) -> str:
    """``text`` with ``joint_states.<name>`` set to ``values`` (added or replaced)."""
    if not NAME_PATTERN.match(name):
        raise YamlEditError(
            f"{name!r} is not a joint-state name: use letters, digits, '_' and '-', not "
            "starting with a digit or '-'"
        )
    data = load_round_trip(text, file)
    if not isinstance(data, dict):
        raise YamlEditError(f"{file}: a workcell file is a mapping of keys at the top level")
    expected = plain(data)
    states = expected.get("joint_states")
    if states is not None and not isinstance(states, dict):
        raise YamlEditError(f"{file}: joint_states: expected a mapping of name to joint angles")
    expected["joint_states"] = {**(states or {}), name: [round(float(v), 4) for v in values]}
    spliced = _splice(text, data, name, values, file)
    if spliced is not None and _same(spliced, expected, file):
        return spliced
    return _dump(data, name, values)


def write_atomically(path: Path, text: str) -> None:
    """Never a half-written workcell; a symlinked workcell is written where it points."""
    with atomic_write(path.resolve(), text=True) as stream:
        stream.write(text)


# --------------------------------------------------------------------------- splicing


def _same(text: str, expected: Any, file: str) -> bool:
    try:
        result = plain(load_round_trip(text, file))
    except YamlEditError:
        return False
    return _rounded(result) == _rounded(expected)


def _rounded(node: Any) -> Any:
    if isinstance(node, dict):
        return {k: _rounded(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_rounded(v) for v in node]
    if isinstance(node, float):
        return round(node, 4)
    return node


def _splice(
    text: str, data: Any, name: str, values: Sequence[float], file: str
) -> str | None:
    """The edited text, or None when the layout needs ruamel's dump instead."""
    lines = text.splitlines(keepends=True)
    newline = "\r\n" if lines and lines[0].endswith("\r\n") else "\n"
    states = data.get("joint_states")
    if "joint_states" not in data:
        if lines:
            _end_line(lines, len(lines) - 1, newline)
        block = ["joint_states:                   # radians" + newline,
                 f"  {name}: {flow_list(values)}" + newline]
        return "".join([*lines, *block])
    if states is None:
        line, _ = data.lc.key("joint_states")
        if lines[line].split("#")[0].strip() != "joint_states:":
            return None  # `joint_states: ~` or similar: let ruamel write it
        _end_line(lines, line, newline)
        return "".join([*lines[: line + 1], f"  {name}: {flow_list(values)}{newline}",
                        *lines[line + 1:]])
    if _is_flow(states) or not states:
        return None
    if name in states:
        try:  # only the numbers' text changes: alignment and comments stay as they are
            return replace_numbers(
                text, file, {("joint_states", name): [format_radians(v) for v in values]}
            )
        except NotEditableInPlace:
            return None  # an anchor, or another number of angles: let ruamel write it
    return _append_entry(lines, states, name, values, newline)


def _end_line(lines: list[str], index: int, newline: str) -> None:
    """Make sure the line a new one goes after is terminated (the file's last line may not)."""
    if not lines[index].endswith(("\n", "\r")):
        lines[index] += newline


def _is_flow(node: Any) -> bool:
    fa = getattr(node, "fa", None)
    return bool(fa is not None and fa.flow_style())


def _append_entry(lines: list[str], states: Any, name: str, values: Sequence[float],
                  newline: str) -> str | None:
    keys = list(states)
    _, key_col = states.lc.key(keys[0])
    last = keys[-1]
    value = states[last]
    if isinstance(value, list) and value and not _is_flow(value):
        end_line, _ = value.lc.item(len(value) - 1)
    elif isinstance(value, list) and _is_flow(value):
        value_line, value_col = states.lc.value(last)
        if _flow_end(lines[value_line], value_col) is None:
            return None  # a flow list over several lines
        end_line = value_line
    else:
        return None
    entry = f"{' ' * key_col}{name}: {flow_list(values)}{newline}"
    _end_line(lines, end_line, newline)
    return "".join([*lines[: end_line + 1], entry, *lines[end_line + 1:]])


def _flow_end(line: str, start: int) -> int | None:
    """Index just after the ``]`` closing the flow list that starts at ``start``."""
    if start >= len(line) or line[start] != "[":
        return None
    depth = 0
    for i in range(start, len(line)):
        if line[i] == "[":
            depth += 1
        elif line[i] == "]":
            depth -= 1
            if depth == 0:
                return i + 1
        elif line[i] == "#":
            return None
    return None


# --------------------------------------------------------------------------- fallback


def _dump(data: Any, name: str, values: Sequence[float]) -> str:
    from ruamel.yaml.comments import CommentedMap, CommentedSeq

    states = data.get("joint_states")
    if not isinstance(states, dict):
        states = CommentedMap()
        data["joint_states"] = states
    seq = CommentedSeq([round(float(v), 4) for v in values])
    seq.fa.set_flow_style()
    states[name] = seq
    out = io.StringIO()
    yaml = _yaml()
    yaml.indent(mapping=2, sequence=4, offset=2)
    yaml.dump(data, out)
    return out.getvalue()
