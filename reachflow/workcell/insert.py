"""Setting lists of numbers in a workcell file: replaced where they are, added where not.

:func:`reachflow.workcell.edit.replace_numbers` changes numbers that are already
written. A calibration writes keys a workcell often lacks (``frame:`` when the sensor
frame was the workcell frame, ``base_rpy_deg`` beside a ``base_position``), so here a
missing key is added to the deepest mapping of its path that the file has, in that
mapping's own style: a line at its indentation after its last entry for a block mapping,
``, key: [...]`` before the closing brace of a flow mapping. Nothing else is touched;
the caller still checks that the result reads back as exactly the intended data.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from reachflow.workcell.edit import (
    KeyPath,
    YamlEditError,
    _merges,
    _reference_counts,
    _value,
    number_spans,
)

if TYPE_CHECKING:
    from yaml.nodes import Node

_INDENT = "  "


def set_number_lists(text: str, file: str, edits: Mapping[KeyPath, Sequence[str]]) -> str:
    """``text`` with each key path set to the list of number texts given: replaced in
    place when the file has it, added otherwise. Raises :class:`YamlEditError` when a
    key cannot be changed on its own (an anchor, a merge, a mapping that is not one)."""
    import yaml

    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        raise YamlEditError(f"{file}: not readable YAML: {' '.join(str(exc).split())}") from None
    if root is None or root.id != "mapping":
        raise YamlEditError(f"{file}: a workcell is a mapping of keys at the top level")
    present: dict[KeyPath, Sequence[str]] = {}
    missing: dict[KeyPath, dict[str, Any]] = {}
    anchors: dict[KeyPath, Node] = {}
    for path, values in edits.items():
        node, depth = _deepest(root, path)
        if depth == len(path):
            present[path] = values
            continue
        anchor = path[:depth]
        _check_anchor(file, node, anchor, path[depth], root)
        anchors[anchor] = node
        tree = missing.setdefault(anchor, {})
        for part in path[depth:-1]:
            tree = tree.setdefault(part, {})
        tree[path[-1]] = list(values)
    changes: list[tuple[int, int, str]] = []
    spans = number_spans(text, file, {p: len(v) for p, v in present.items()})
    for path, values in present.items():
        changes.extend(
            (start, end, value) for (start, end), value in zip(spans[path], values, strict=True)
        )
    newline = "\r\n" if "\r\n" in text else "\n"
    for anchor, tree in missing.items():
        changes.append(_insertion(text, anchors[anchor], tree, newline))
    for start, end, replacement in sorted(changes, key=lambda c: (c[0], c[1]), reverse=True):
        text = text[:start] + replacement + text[end:]
    return text


def _deepest(root: Node, path: KeyPath) -> tuple[Node, int]:
    """The deepest node of ``path`` written in the file, and how many parts lead to it."""
    node = root
    for depth, part in enumerate(path):
        child = _value(node, part)
        if child is None:
            return node, depth
        node = child
    return node, len(path)


def _check_anchor(file: str, node: Node, anchor: KeyPath, key: str, root: Node) -> None:
    where = ".".join(anchor) or "the top level"
    line = node.start_mark.line + 1
    if node.id != "mapping":
        raise YamlEditError(
            f"{file}:{line}: {where}: expected a mapping to add {key} to; write "
            f"{where}: {{{key}: [...]}} yourself, then run this again"
        )
    if _merges(node):
        raise YamlEditError(
            f"{file}:{line}: {where}: takes keys from an anchor ('<<:'), so {key} may come "
            f"from there; write {key}: [...] in {where} itself first"
        )
    if _reference_counts(root).get(id(node), 0) > 1:
        raise YamlEditError(
            f"{file}:{line}: {where}: is written through an anchor used elsewhere too, so "
            "adding to it would change those places; write it out in full here"
        )


def _insertion(
    text: str, mapping: Node, tree: dict[str, Any], newline: str
) -> tuple[int, int, str]:
    """Where and what to insert so that ``mapping`` gains the keys of ``tree``."""
    if mapping.flow_style:
        entries = ", ".join(_flow_entry(k, v) for k, v in tree.items())
        if mapping.value:
            end = mapping.value[-1][1].end_mark.index
            return end, end, f", {entries}"
        start = mapping.start_mark.index + 1  # just inside "{"
        return start, start, entries
    indent = " " * mapping.value[0][0].start_mark.column
    lines = _block_lines(tree, indent)
    after = _last_line(mapping)
    index = _line_end(text, after)
    lead = "" if index > 0 and text[index - 1] == "\n" else newline
    return index, index, lead + newline.join(lines) + newline


def _flow_entry(key: str, value: Any) -> str:
    if isinstance(value, dict):
        return f"{key}: {{{', '.join(_flow_entry(k, v) for k, v in value.items())}}}"
    return f"{key}: [{', '.join(value)}]"


def _block_lines(tree: dict[str, Any], indent: str) -> list[str]:
    lines = []
    for key, value in tree.items():
        if isinstance(value, dict):
            lines.append(f"{indent}{key}:")
            lines.extend(_block_lines(value, indent + _INDENT))
        else:
            lines.append(f"{indent}{key}: [{', '.join(value)}]")
    return lines


def _last_line(node: Node) -> int:
    """The last line (0-based) holding any of ``node``'s own text."""
    if node.id == "scalar" or getattr(node, "flow_style", False):
        end = node.end_mark
        # A block scalar (| or >) ends at the start of the line after its text.
        return end.line - 1 if end.column == 0 and end.line > node.start_mark.line else end.line
    children = node.value if node.id == "sequence" else [n for pair in node.value for n in pair]
    return max((_last_line(child) for child in children), default=node.start_mark.line)


def _line_end(text: str, line: int) -> int:
    """The index just after line ``line``'s line break (or the end of the text)."""
    index = 0
    for _ in range(line + 1):
        found = text.find("\n", index)
        if found < 0:
            return len(text)
        index = found + 1
    return index
