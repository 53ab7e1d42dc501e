"""Progress of a run on a terminal: data time covered, real-time factor, time left.

A replay of half an hour takes up to a minute; silence for that long looks like a hang.
So when stderr is a terminal (and not ``--quiet``) the CLI gives a run a
:class:`RunProgress`, drawn with tqdm (a well-kept library, rather than hand-made escape
codes). The run calls :meth:`RunProgress.advance` with each sample's time; that call
does almost nothing (a counter), and the bar is redrawn at most every
:data:`REFRESH_S` of wall time, so a run with progress is as fast as one without.
Lines the run prints meanwhile go through :meth:`RunProgress.write`, above the bar. When
stderr is not a terminal there is no bar at all: logs and pipes get no escape codes.
"""

from __future__ import annotations

import os
import sys
import time
from typing import IO, Any

REFRESH_S = 0.25
"""Redraw the bar at most this often (wall time)."""
CHECK_EVERY = 128
"""Look at the wall clock once per this many samples."""


def wants_progress(quiet: bool, stream: IO[str] | None = None) -> bool:
    """Progress only on a terminal, and not with ``--quiet``."""
    stream = sys.stderr if stream is None else stream
    return not quiet and bool(getattr(stream, "isatty", lambda: False)())


def _size(stream: IO[str]) -> tuple[int, int]:
    """The terminal's (columns, lines), zeros when it does not say (a terminal of size
    0 x 0, as a fresh pseudo-terminal is: tqdm would then draw nothing at all)."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (OSError, ValueError, AttributeError):
        return 0, 0
    return size.columns, size.lines


class RunProgress:
    """One bar per run: ``label 42%|████ | 512/1200 s of data, 38× real time, 0:18 left``."""

    def __init__(self, label: str, stream: IO[str] | None = None) -> None:
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self._bar: Any = None
        self._first: float | None = None
        self._count = 0
        self._wall0 = 0.0
        self._last_draw = 0.0

    def start(self, span: tuple[float, float] | None) -> None:
        """The run begins; ``span`` is its data's (first, last) time when known."""
        from tqdm import tqdm

        total = None if span is None else max(span[1] - span[0], 0.0)
        self._first = None if span is None else span[0]
        self._wall0 = self._last_draw = time.perf_counter()
        fmt = (
            "{desc} {percentage:3.0f}%|{bar:24}| {n:.0f}/{total:.0f} s of data, {postfix}"
            if total
            else "{desc} {n:.0f} s of data, {postfix}"
        )
        columns, lines = _size(self.stream)
        self._bar = tqdm(
            total=total or None, desc=self.label, file=self.stream, bar_format=fmt,
            leave=False, ncols=columns or 80, nrows=lines or 24,
            dynamic_ncols=bool(columns), mininterval=REFRESH_S,
        )

    def advance(self, t: float) -> None:
        """The run reached data time ``t``."""
        self._count += 1
        if self._count % CHECK_EVERY:
            return
        now = time.perf_counter()
        if self._bar is None or now - self._last_draw < REFRESH_S:
            return
        self._last_draw = now
        if self._first is None:
            self._first = t
        covered = t - self._first
        wall = now - self._wall0
        factor = covered / wall if wall > 0 else 0.0
        text = f"{factor:.0f}× real time"
        total = self._bar.total
        if total and factor > 0:
            left = max(total - covered, 0.0) / factor
            text += f", {int(left // 60)}:{int(left % 60):02d} left"
        self._bar.n = covered
        self._bar.set_postfix_str(text, refresh=False)
        self._bar.refresh()

    def write(self, line: str) -> None:
        """Print ``line`` above the bar (or plainly, when there is none)."""
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream)

    def close(self) -> None:
        """Remove the bar (the summary follows); safe twice."""
        bar, self._bar = self._bar, None
        if bar is not None:
            bar.close()
