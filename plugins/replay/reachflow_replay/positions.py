"""Reading a positions CSV: the DESIGN.md contract, checked line by line.

The file has the header ``t,x,y,z``; ``t`` is seconds, ``x,y,z`` metres in the workcell
frame, and all three position fields are empty where the sensor lost the hand. Every
problem is reported as one line naming the file and the line, with the fix, because
users write and edit these files by hand.

The file is streamed with the ``csv`` module (one row at a time, never a list of the
whole file), so a long recording costs no memory. The same checks run in :meth:`scan`,
which the source calls at ``open()`` so a run never starts a robot and then stops at a
broken line an hour into the file.
"""

from __future__ import annotations

import codecs
import csv
import math
from collections.abc import Generator, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from reachflow.api import ComponentError, HandSample

HEADER = ("t", "x", "y", "z")
HEADER_TEXT = ",".join(HEADER)

Position = tuple[float, float, float]


@dataclass(frozen=True)
class Window:
    """The part of the file to replay: samples with ``start_s <= t <= end_s`` (file time)."""

    start_s: float | None = None
    end_s: float | None = None

    def describe(self) -> str:
        parts = []
        if self.start_s is not None:
            parts.append(f"start_s={self.start_s:g}")
        if self.end_s is not None:
            parts.append(f"end_s={self.end_s:g}")
        return " and ".join(parts)


@dataclass(frozen=True)
class ScanSummary:
    """What a full check of the file found inside the window."""

    samples: int
    lost: int
    first_t: float | None
    last_t: float | None


class PositionsFile:
    """One positions CSV, read lazily; every read validates what it reads.

    ``path`` is the resolved file; ``label`` is how messages name it (the path as the
    workcell wrote it, so ``session.csv:17: ...`` points where the user looks).
    """

    def __init__(self, path: Path, label: str | None = None, window: Window | None = None) -> None:
        self.path = path
        self.label = label or str(path)
        self.window = window or Window()

    # ------------------------------------------------------------------ public

    def scan(self) -> ScanSummary:
        """Check every line up to the end of the window; raise on the first problem.

        Lines after ``end_s`` are never replayed, so they are not read either.
        """
        samples = lost = 0
        first_t = last_t = None
        for t, position in self._windowed_rows():
            if first_t is None:
                first_t = t
            last_t = t
            samples += 1
            if position is None:
                lost += 1
        return ScanSummary(samples, lost, first_t, last_t)

    def first_time(self) -> float | None:
        """The time of the first sample in the window, reading no further than that."""
        for t, _ in self._windowed_rows():
            return t
        return None

    def samples(self) -> Generator[HandSample, None, None]:
        """Stream the window as hand samples; a lost hand gives ``HandSample(t, None)``."""
        for t, position in self._windowed_rows():
            yield HandSample(t, position)

    # ------------------------------------------------------------------ reading

    def _windowed_rows(self) -> Iterator[tuple[float, Position | None]]:
        start, end = self.window.start_s, self.window.end_s
        for t, position in self._rows():
            if start is not None and t < start:
                continue
            if end is not None and t > end:
                return  # timestamps never go backwards, so nothing later is inside
            yield t, position

    def _rows(self) -> Iterator[tuple[float, Position | None]]:
        """Every data row, validated: ``(t, (x, y, z))`` or ``(t, None)`` when lost."""
        with self._open() as stream:
            reader = csv.reader(stream)
            try:
                self._check_header(reader)
                previous = -math.inf
                for row in reader:
                    if not row or (len(row) == 1 and not row[0].strip()):
                        continue  # blank lines (a trailing newline, a gap) carry nothing
                    line = reader.line_num
                    if len(row) != len(HEADER):
                        raise self._error(
                            line,
                            f"{len(row)} columns; expected {len(HEADER)} ({HEADER_TEXT}), "
                            "with x,y,z left empty where the hand was lost",
                        )
                    fast = _fast_row(row)
                    if fast is not None and fast[0] >= previous:
                        previous = fast[0]
                        yield fast
                        continue
                    t = self._time(row[0], line)
                    if t < previous:
                        raise self._error(
                            line,
                            f"t={t:g} is earlier than the previous sample ({previous:g}); "
                            "timestamps must not go backwards",
                        )
                    previous = t
                    yield t, self._position(row, line)
            except UnicodeDecodeError:
                # The decoder reads ahead in blocks, so the reader's line count lags
                # behind the bad byte: find its line in the bytes themselves.
                line, byte = _first_non_utf8(self.path)
                raise self._error(
                    line, f"byte 0x{byte:02x} is not UTF-8 text; save the CSV as UTF-8"
                ) from None
            except csv.Error as exc:
                raise self._error(reader.line_num, f"not valid CSV ({exc})") from None

    def _open(self) -> TextIO:
        try:
            return open(self.path, encoding="utf-8-sig", newline="")
        except FileNotFoundError:
            raise ComponentError(
                f"positions file {self.path} does not exist "
                "(relative paths resolve against the workcell file's folder); write one "
                "with `reachflow simulate WORKCELL --out FILE`, or record one with "
                "`reachflow record`"
            ) from None
        except IsADirectoryError:
            raise ComponentError(
                f"positions file {self.path} is a folder; expected a CSV file"
            ) from None
        except OSError as exc:
            raise ComponentError(
                f"cannot read positions file {self.path}: {exc.strerror or exc}"
            ) from None

    def _check_header(self, reader: Iterator[list[str]]) -> None:
        header = next(reader, None)
        if header is None:
            raise ComponentError(
                f"{self.label}: the file is empty; expected the header {HEADER_TEXT!r} "
                "and one sample per line"
            )
        if tuple(name.strip() for name in header) != HEADER:
            raise self._error(
                1, f"header is {','.join(header)!r}; expected {HEADER_TEXT!r} as the first line"
            )

    def _time(self, text: str, line: int) -> float:
        if not text.strip():
            raise self._error(line, "t is empty; every sample needs a time in seconds")
        return self._finite("t", text, line)

    def _position(self, row: list[str], line: int) -> Position | None:
        x, y, z = row[1], row[2], row[3]
        empty = [name for name, text in zip("xyz", (x, y, z), strict=True) if not text.strip()]
        if len(empty) == 3:
            return None
        if empty:
            raise self._error(
                line,
                f"{','.join(empty)} empty but not all of x,y,z; leave all three empty where "
                "the hand was lost, or give all three",
            )
        return (self._finite("x", x, line), self._finite("y", y, line), self._finite("z", z, line))

    def _finite(self, name: str, text: str, line: int) -> float:
        try:
            value = float(text)
        except ValueError:
            raise self._error(line, f"{name}={text.strip()!r} is not a number") from None
        if not math.isfinite(value):
            hint = (
                "; leave x,y,z empty where the hand was lost" if name != "t" else ""
            )
            raise self._error(line, f"{name}={text.strip()} is not a finite number{hint}")
        return value

    def _error(self, line: int, message: str) -> ComponentError:
        return ComponentError(f"{self.label}:{line}: {message}")


def _fast_row(row: list[str]) -> tuple[float, Position | None] | None:
    """A well-formed row's ``(t, position)`` without the per-field checks, or None for
    the careful path (which gives the located message when the row is wrong).

    Why: parsing was a fifth of a busy replay's time, most of it the checks that every
    good row passes. ``float`` takes the same texts the careful path takes (surrounding
    blanks included); the sum is finite only when every value is (an overflowing sum
    of finite values just takes the careful path).
    """
    t_text, x, y, z = row
    try:
        t = float(t_text)
        if not x and not y and not z:
            return (t, None) if math.isfinite(t) else None
        position = (float(x), float(y), float(z))
    except ValueError:
        return None
    if not math.isfinite(t + position[0] + position[1] + position[2]):
        return None
    return t, position


def _first_non_utf8(path: Path, block: int = 1 << 20) -> tuple[int, int]:
    """(line number, byte value) of the first byte that is not valid UTF-8 in ``path``,
    read in blocks so that a large file is never held whole."""
    decoder = codecs.getincrementaldecoder("utf-8")()
    line, offset_lines = 1, 0
    with open(path, "rb") as stream:
        while chunk := stream.read(block):
            pending = len(decoder.getstate()[0])  # a character split across two blocks
            try:
                decoder.decode(chunk)
            except UnicodeDecodeError as exc:
                index = max(exc.start - pending, 0)
                return offset_lines + line + chunk.count(b"\n", 0, index), chunk[index]
            offset_lines += chunk.count(b"\n")
    return offset_lines + line, 0
