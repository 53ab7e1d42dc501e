"""Changing numbers in a workcell file without touching anything else in it.

Commands that write what they measured into a user's workcell (``teach areas``,
``teach joints``) must keep its comments, blank lines, flow or block style, alignment
and line endings byte for byte. The text of each number is replaced where the YAML
composer's marks say it stands; nothing is re-serialised. A list written through an
anchor (``*name``) or a ``<<:`` merge is refused: changing it would change other places
too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from yaml.nodes import Node

KeyPath = tuple[str, ...]

_NUMBER_TAGS = ("tag:yaml.org,2002:float", "tag:yaml.org,2002:int")
_MERGE_TAG = "tag:yaml.org,2002:merge"


class YamlEditError(Exception):
    """The numbers cannot be changed in place; the message names the file, line and key."""


def replace_numbers(text: str, file: str, edits: Mapping[KeyPath, Sequence[str]]) -> str:
    """``text`` with the numbers of each list at a key path replaced by the given texts.

    Each list must already hold exactly as many plain numbers as replacements given.
    """
    spans = number_spans(text, file, {path: len(values) for path, values in edits.items()})
    changes = sorted(
        (
            (start, end, replacement)
            for path, values in edits.items()
            for (start, end), replacement in zip(spans[path], values, strict=True)
        ),
        reverse=True,
    )
    for start, end, replacement in changes:
        text = text[:start] + replacement + text[end:]
    return text


def number_spans(
    text: str, file: str, lists: Mapping[KeyPath, int]
) -> dict[KeyPath, list[tuple[int, int]]]:
    """Character spans in ``text`` of the numbers of the list at each key path, which
    must hold the given count of plain numbers; raises :class:`YamlEditError` when one
    cannot be edited on its own."""
    import yaml

    try:
        # The pure-Python composer: its marks index characters of this very string.
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        raise YamlEditError(f"{file}: not readable YAML: {' '.join(str(exc).split())}") from None
    uses = _reference_counts(root)
    found: dict[KeyPath, list[tuple[int, int]]] = {}
    for path, count in lists.items():
        key = ".".join(path)
        chain: list[Node] = []
        node = root
        for part in path:
            parent, node = node, _value(node, part)
            if node is None:
                where = parent if parent is not None else root
                owner = ".".join(path[: len(chain)]) or "the top level"
                how = "comes from a merged anchor ('<<:')" if _merges(parent) else "is missing"
                raise _located(file, where, key, (
                    f"{how}; write {part}: [...] in {owner} itself to change it"
                ))
            chain.append(node)
        items = node.value if node.id == "sequence" else []
        shared = [n for n in (*chain, *items) if uses.get(id(n), 0) > 1]
        if shared:
            raise _located(file, shared[0], key, (
                "is written through an anchor used elsewhere too, so changing it would "
                "change those places; write it out in full here"
            ))
        if len(items) != count or not all(
            i.id == "scalar" and i.tag in _NUMBER_TAGS and not i.style for i in items
        ):
            raise _located(file, node, key, f"expected a list of {count} plain numbers")
        found[path] = [(i.start_mark.index, i.end_mark.index) for i in items]
    return found


def _located(file: str, node: Node, key: str, message: str) -> YamlEditError:
    return YamlEditError(f"{file}:{node.start_mark.line + 1}: {key}: {message}")


def _merges(mapping: Node | None) -> bool:
    """Whether ``mapping`` takes keys from an anchor with ``<<:``."""
    return (
        mapping is not None
        and mapping.id == "mapping"
        and any(k.id == "scalar" and k.tag == _MERGE_TAG for k, _ in mapping.value)
    )


def _value(mapping: Node | None, key: str) -> Node | None:
    """The value node of ``key`` written in ``mapping`` itself (not merged in)."""
    if mapping is None or mapping.id != "mapping":
        return None
    for key_node, value_node in mapping.value:
        if key_node.id == "scalar" and key_node.tag != _MERGE_TAG and key_node.value == key:
            return value_node
    return None


def _reference_counts(root: Node | None) -> dict[int, int]:
    """How many times each node is referred to: more than once means an alias."""
    counts: dict[int, int] = {}
    stack = [root] if root is not None else []
    while stack:
        node = stack.pop()
        counts[id(node)] = counts.get(id(node), 0) + 1
        if counts[id(node)] > 1:
            continue
        if node.id == "sequence":
            stack.extend(node.value)
        elif node.id == "mapping":
            stack.extend(n for pair in node.value for n in pair)
    return counts
