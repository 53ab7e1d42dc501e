"""Located diagnostics: every problem in a workcell file names its file, line, column and key.

A user who mistypes a key should be told where, what was expected and how to fix it, in
one line an editor can jump to (``FILE:LINE:COL: key.path: message``), never shown a
traceback. Warnings use the same shape with ``warning: `` in front of the message, so
tools that split on the first four colons still find the message.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

KeyPath = tuple[str | int, ...]
"""Where a value sits in the file: ``("areas", "QC1_in", "radius")``, ``("outputs", 0)``."""

ERROR = "error"
WARNING = "warning"


def format_key_path(path: Sequence[str | int]) -> str:
    """``("areas", "N", "radius")`` -> ``areas.N.radius``; ``("outputs", 0, "path")`` ->
    ``outputs[0].path``."""
    text = ""
    for part in path:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """``"; did you mean 'radius'?"`` for the closest choice, or ``""`` when none is close."""
    matches = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{matches[0]}'?" if matches else ""


@dataclass(frozen=True)
class Diagnostic:
    """One problem found in a workcell file. ``line`` and ``col`` are 1-based."""

    file: str
    line: int
    col: int
    key_path: str
    message: str
    severity: str = ERROR
    origin: str | None = None
    """Set when the value came from the command line, not the file: ``--set KEY=VALUE``,
    shown instead of ``FILE:LINE:COL``."""

    @property
    def is_error(self) -> bool:
        return self.severity == ERROR

    def with_origin(self, origin: str) -> Diagnostic:
        return dataclasses.replace(self, origin=origin)

    def format(self) -> str:
        """``FILE:LINE:COL: key.path: message`` (``--set KEY=VALUE: key.path: message``
        for a value given on the command line); the key path is left out for problems
        that belong to the whole file (empty file, unreadable file)."""
        where = f"{self.origin}:" if self.origin else f"{self.file}:{self.line}:{self.col}:"
        key = f" {self.key_path}:" if self.key_path else ""
        prefix = " warning:" if self.severity == WARNING else ""
        return f"{where}{key}{prefix} {self.message}"

    def sort_key(self) -> tuple[int, int, int, str]:
        return (self.line, self.col, 0 if self.is_error else 1, self.message)


@dataclass(frozen=True)
class WorkcellProblem:
    """A problem a plugin found across a workcell's components (``reachflow_check_workcell``).

    The validator turns it into a :class:`Diagnostic` with the file, line and column of
    ``path``: the nearest key written in the file when the value itself is absent (a
    ``mode`` left at its default is reported at ``robot``).
    """

    path: KeyPath
    """The key path the problem is about: ``("task", "type")``, ``("outputs", 0, "path")``."""
    message: str
    """What is wrong and how to fix it, one line."""
    severity: str = ERROR
    """:data:`ERROR` (the workcell does not load) or :data:`WARNING`."""
    at_key: bool = False
    """Point at the key itself rather than at its value."""


class WorkcellInvalid(Exception):
    """A workcell file failed validation; ``diagnostics`` holds every problem found.

    ``str()`` is the formatted diagnostics, one per line, so an uncaught one still reads
    well.
    """

    def __init__(self, diagnostics: Sequence[Diagnostic]) -> None:
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        super().__init__("\n".join(d.format() for d in self.diagnostics))

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.is_error]
