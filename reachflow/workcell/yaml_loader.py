"""A safe YAML loader that remembers the line and column of every key and value.

PyYAML's ``safe_load`` forgets where values came from, accepts duplicate keys silently
(the last one wins) and happily expands an alias bomb into billions of objects. Here the
file is composed into YAML nodes (which keep their marks), the expanded size is counted
on the node graph *before* anything is built, and plain dicts, lists and scalars are then
constructed while a :class:`Locations` map records where each path came from.

Only plain data is allowed: mappings, lists, strings, numbers, booleans and null. Any
other tag (``!!python/object``, ``!!binary``, ``!custom``) is refused with its location.
Timestamps (``2024-05-01``) stay the strings they were written as, so the data is
always JSON-compatible. Mapping keys are always strings: ``on:`` and ``1:`` are the keys
``"on"`` and ``"1"``, not ``True`` and ``1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from reachflow.workcell.errors import Diagnostic, KeyPath, WorkcellInvalid, format_key_path

MAX_FILE_BYTES = 1 << 20
"""A workcell is a few kilobytes; anything this large is the wrong file."""
MAX_NODES = 100_000
"""Refuse files that expand (through aliases) to more values than this."""
MAX_DEPTH = 64
"""Refuse nesting deeper than this; a workcell needs five levels."""

_TAG = "tag:yaml.org,2002:"
_STR, _INT, _FLOAT, _BOOL, _NULL = (f"{_TAG}{t}" for t in ("str", "int", "float", "bool", "null"))
_TIMESTAMP, _SEQ, _MAP, _MERGE = (f"{_TAG}{t}" for t in ("timestamp", "seq", "map", "merge"))
_SCALAR_TAGS = frozenset({_STR, _INT, _FLOAT, _BOOL, _NULL, _TIMESTAMP})

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""libyaml when available: faster, and it limits nesting itself."""


@dataclass(frozen=True)
class Position:
    """A 1-based line and column in the file."""

    line: int
    col: int


_START = Position(1, 1)


class Locations:
    """Where each key and value of the loaded data was written.

    Paths are tuples of mapping keys and list indexes. Looking up a path that has no
    entry (a value that is missing, so an error about it) falls back to the nearest
    ancestor, so every diagnostic can still point somewhere useful.
    """

    def __init__(self) -> None:
        self._values: dict[KeyPath, Position] = {}
        self._keys: dict[KeyPath, Position] = {}

    def record_value(self, path: KeyPath, node: Node) -> None:
        self._values[path] = _position(node)

    def record_key(self, path: KeyPath, node: Node) -> None:
        self._keys[path] = _position(node)

    def value(self, path: KeyPath) -> Position:
        """Where the value at ``path`` starts (or its nearest recorded ancestor)."""
        path = tuple(path)
        while path:
            if path in self._values:
                return self._values[path]
            path = path[:-1]
        return self._values.get((), _START)

    def key(self, path: KeyPath) -> Position:
        """Where the key naming ``path`` is written; list items and the root have no key,
        so their value position is used."""
        path = tuple(path)
        if path in self._keys:
            return self._keys[path]
        return self.value(path)


@dataclass(frozen=True)
class LoadedYaml:
    data: Any
    locations: Locations


def load_yaml_file(path: str | Path, display: str | None = None) -> LoadedYaml:
    """Read and parse ``path``; raises :class:`WorkcellInvalid` with every problem found.

    ``display`` is the file name used in diagnostics (default: ``path`` as given).
    """
    file = display if display is not None else str(path)
    return parse_yaml(read_text(Path(path), file), file)


def read_text(path: Path, file: str) -> str:
    """The file's text, decoded as UTF-8 (a byte-order mark is allowed)."""

    def fail(message: str, line: int = 1, col: int = 1) -> WorkcellInvalid:
        return WorkcellInvalid([Diagnostic(file, line, col, "", message)])

    try:
        with path.open("rb") as stream:
            raw = stream.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise fail("no such file; check the path") from None
    except IsADirectoryError:
        raise fail("is a folder, not a workcell file; name the .yaml file inside it") from None
    except PermissionError:
        raise fail("cannot read the file: permission denied") from None
    except OSError as exc:
        raise fail(f"cannot read the file: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise fail(
            f"the file is larger than {MAX_FILE_BYTES // 1024} KiB; a workcell is a few KB of "
            "YAML: is this the right file?"
        )
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise fail(
            f"the file is not UTF-8 text (byte 0x{raw[exc.start]:02x}); save it as UTF-8",
            line,
            col,
        ) from None


def parse_yaml(text: str, file: str) -> LoadedYaml:
    """Parse one YAML document into plain data plus its :class:`Locations`.

    Raises :class:`WorkcellInvalid` for syntax errors, refused tags, duplicate keys,
    alias bombs and recursive aliases, reporting every such problem in the file. An
    empty document gives ``data=None``; deciding whether that is acceptable is the
    caller's job.
    """
    try:
        root = yaml.compose(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        raise WorkcellInvalid([_syntax_diagnostic(exc, text, file)]) from None
    except RecursionError:
        raise WorkcellInvalid(
            [Diagnostic(file, 1, 1, "", f"nested deeper than {MAX_DEPTH} levels")]
        ) from None
    locations = Locations()
    if root is None:
        return LoadedYaml(None, locations)
    size, cycle = _expanded_size(root)
    if cycle is not None:
        raise WorkcellInvalid(
            [
                Diagnostic(
                    file, *_astuple(_position(cycle)), "",
                    "an alias refers to the mapping or list that contains it (a recursive "
                    "anchor); a workcell cannot contain cycles",
                )
            ]
        )
    if size > MAX_NODES:
        raise WorkcellInvalid(
            [
                Diagnostic(
                    file, *_astuple(_position(root)), "",
                    f"the file expands to {size} values through its aliases (*name), more "
                    f"than the limit of {MAX_NODES}; a workcell needs a few hundred: remove "
                    "the nested aliases",
                )
            ]
        )
    builder = _Builder(file, locations)
    data = builder.build(root, (), 0)
    if builder.diagnostics:
        # An anchored mapping merged in several places repeats its own problems.
        raise WorkcellInvalid(list(dict.fromkeys(builder.diagnostics)))
    return LoadedYaml(data, locations)


# ------------------------------------------------------------------ construction


class _Builder:
    """Builds plain Python data from nodes, recording locations and collecting errors."""

    def __init__(self, file: str, locations: Locations) -> None:
        self.file = file
        self.locations = locations
        self.diagnostics: list[Diagnostic] = []
        self._scalars = yaml.SafeLoader("")  # only its scalar constructors are used

    def error(self, node: Node, path: KeyPath, message: str) -> None:
        pos = _position(node)
        self.diagnostics.append(
            Diagnostic(self.file, pos.line, pos.col, format_key_path(path), message)
        )

    def build(self, node: Node, path: KeyPath, depth: int) -> Any:
        self.locations.record_value(path, node)
        if depth > MAX_DEPTH:
            self.error(node, path, f"nested deeper than {MAX_DEPTH} levels")
            return None
        if isinstance(node, ScalarNode):
            return self._scalar(node, path)
        if isinstance(node, SequenceNode):
            if node.tag != _SEQ:
                self._refuse_tag(node, path)
                return None
            return [self.build(item, (*path, i), depth + 1) for i, item in enumerate(node.value)]
        if isinstance(node, MappingNode):
            if node.tag != _MAP:
                self._refuse_tag(node, path)
                return None
            return self._mapping(node, path, depth)
        self.error(node, path, "unsupported YAML node")
        return None

    def _refuse_tag(self, node: Node, path: KeyPath) -> None:
        self.error(
            node,
            path,
            f"the YAML tag '{_short_tag(node.tag)}' is not allowed; a workcell holds only "
            "plain mappings, lists, strings, numbers, true/false and null: remove the tag",
        )

    def _scalar(self, node: ScalarNode, path: KeyPath) -> Any:
        tag = node.tag
        if tag not in _SCALAR_TAGS:
            self._refuse_tag(node, path)
            return None
        if tag in (_STR, _TIMESTAMP):
            return node.value
        if tag == _NULL:
            return None
        try:
            if tag == _BOOL:
                return self._scalars.construct_yaml_bool(node)
            if tag == _INT:
                return self._scalars.construct_yaml_int(node)
            value = self._scalars.construct_yaml_float(node)
        except (ValueError, KeyError, yaml.YAMLError):
            text = node.value
            if tag == _INT and len(text) > MAX_SHOWN and text.lstrip("+-").isdigit():
                message = (f"a {len(text):,}-digit integer is far larger than any option "
                           "takes; write a sensible number")
            else:
                message = f"'{_shortened(text)}' is not a valid {_short_tag(tag)}"
            self.error(node, path, message)
            return None
        if not math.isfinite(value):
            self.error(node, path,
                       f"{_shortened(node.value)} is not a finite number; write a number")
            return None
        return value

    def _mapping(self, node: MappingNode, path: KeyPath, depth: int) -> dict[str, Any]:
        result: dict[str, Any] = {}
        merges: list[Node] = []
        first_seen: dict[str, int] = {}
        explicit: list[tuple[str, Node, Node]] = []
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE:
                merges.append(value_node)
                continue
            key = self._key(key_node, path)
            if key is None:
                continue
            line = _position(key_node).line
            if key in first_seen:
                self.error(
                    key_node,
                    (*path, key),
                    f"duplicate key '{key}' (lines {first_seen[key]} and {line}); "
                    "keep only one of them",
                )
                continue
            first_seen[key] = line
            explicit.append((key, key_node, value_node))
        for source in merges:
            self._merge(source, path, depth, result)
        for key, key_node, value_node in explicit:
            self.locations.record_key((*path, key), key_node)
            result[key] = self.build(value_node, (*path, key), depth + 1)
        return result

    def _merge(self, source: Node, path: KeyPath, depth: int, into: dict[str, Any]) -> None:
        """``<<: *defaults`` (or ``<<: [*a, *b]``): keys not already present are added;
        explicit keys of the mapping override them, earlier sources beat later ones."""
        sources = source.value if isinstance(source, SequenceNode) else [source]
        merged: dict[str, Any] = {}
        for item in reversed(sources):
            if not isinstance(item, MappingNode) or item.tag != _MAP:
                self.error(item, path, "'<<' merges mappings only: write '<<: *anchor' of "
                           "a mapping")
                continue
            merged.update(self._mapping(item, path, depth))
        for key, value in merged.items():
            into.setdefault(key, value)

    def _key(self, node: Node, path: KeyPath) -> str | None:
        if not isinstance(node, ScalarNode):
            self.error(node, path, "a key must be a plain name, not a list or mapping")
            return None
        if node.tag not in _SCALAR_TAGS:
            self._refuse_tag(node, path)
            return None
        return str(node.value)


# ------------------------------------------------------------------ helpers


def _children(node: Node) -> list[Node]:
    if isinstance(node, SequenceNode):
        return list(node.value)
    if isinstance(node, MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _expanded_size(root: Node) -> tuple[int, Node | None]:
    """How many values the document becomes once every alias is expanded, and the node
    whose alias refers to its own ancestor (a cycle), if any. Linear in the number of
    *distinct* nodes, so a billion-laughs file is measured without being expanded."""
    sizes: dict[int, int] = {}
    in_progress: set[int] = set()
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        ident = id(node)
        if children_done:
            in_progress.discard(ident)
            sizes[ident] = 1 + sum(sizes[id(child)] for child in _children(node))
            continue
        if ident in sizes:
            continue
        if ident in in_progress:
            return 0, node
        in_progress.add(ident)
        stack.append((node, True))
        for child in _children(node):
            if id(child) in in_progress:
                return 0, child
            if id(child) not in sizes:
                stack.append((child, False))
    return sizes[id(root)], None


def _position(node: Node) -> Position:
    mark = node.start_mark
    return Position(mark.line + 1, mark.column + 1)


def _astuple(pos: Position) -> tuple[int, int]:
    return (pos.line, pos.col)


MAX_SHOWN = 40
"""Echoed input is cut to this many characters: an error line stays one readable line."""


def _shortened(text: str) -> str:
    if len(text) <= MAX_SHOWN:
        return text
    return f"{text[:MAX_SHOWN - 3]}... ({len(text):,} characters)"


def _short_tag(tag: str) -> str:
    return "!!" + tag[len(_TAG):] if tag.startswith(_TAG) else tag


def _syntax_diagnostic(exc: yaml.YAMLError, text: str, file: str) -> Diagnostic:
    """A YAML syntax error as one located line (the problem, then its context)."""
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    if mark is not None:
        line, col = mark.line + 1, mark.column + 1
    elif isinstance(getattr(exc, "position", None), int):  # ReaderError: bad character
        index = exc.position  # type: ignore[attr-defined]
        line = text.count("\n", 0, index) + 1
        col = index - (text.rfind("\n", 0, index) + 1) + 1
    else:
        line, col = 1, 1
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    context = getattr(exc, "context", None)
    if context and "single document" in context:
        return Diagnostic(
            file, line, col, "",
            "the file holds more than one YAML document ('---'); a workcell is one "
            "document: remove the extra '---' line",
        )
    context_mark = getattr(exc, "context_mark", None)
    message = f"YAML syntax error: {problem}"
    if context:
        where = f" at line {context_mark.line + 1}" if context_mark is not None else ""
        message += f" ({context}{where})"
    lines = text.splitlines()
    if 0 < line <= len(lines) and lines[line - 1][col - 1 : col] == "\t":
        message += "; indent with spaces, not tabs"
    elif any(sign in problem for sign in _INDENT_PROBLEMS):
        message += _indent_hint(lines, line)
    return Diagnostic(file, line, col, "", message)


_INDENT_PROBLEMS = (
    "expected <block end>",
    "mapping values are not allowed",
    "did not find expected key",
    "did not find expected '-' indicator",
)
"""PyYAML's words for what is, nearly always, a line indented differently from its
siblings; its bare message says nothing about indentation."""


def _indent_hint(lines: list[str], line: int) -> str:
    """``; check the indentation of line 5 (3 spaces; line 4 has 2) ...``."""
    def indent(text: str) -> int:
        return len(text) - len(text.lstrip(" "))

    if not 0 < line <= len(lines):
        return "; check the indentation: keys of one mapping start in the same column"
    here = indent(lines[line - 1])
    above = next(
        (n for n in range(line - 1, 0, -1) if lines[n - 1].strip()
         and not lines[n - 1].lstrip().startswith("#")),
        None,
    )
    if above is None:
        return "; check the indentation: keys of one mapping start in the same column"
    return (
        f"; check the indentation of line {line} ({here} spaces; line {above} has "
        f"{indent(lines[above - 1])}): keys of one mapping start in the same column, and "
        "a value on the same line as its key cannot have keys of its own below it"
    )
