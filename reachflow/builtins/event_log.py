"""The ``event-log`` output: the run's events as JSON Lines, one object per line, in order.

The file is what outside tools (plots, spreadsheets, ``reachflow eval``) read, so it is
written to be trusted:

- It appears complete or not at all. Events go to a temporary file beside the target
  (``run.jsonl.<random>.partial``), which ``close()`` flushes, fsyncs and renames over
  the target with :func:`os.replace`. A reader never sees half a log, and a previous
  log stays intact until the new one is whole. ``close()`` renames after a failed run
  too: the log of a run that went wrong is the one a user most needs. Only a run that
  never produced an event (it failed while opening its components) leaves the previous
  log alone and removes its empty temporary file.
- A crash still leaves the data. The temporary file is flushed to the operating system
  at least every :data:`FLUSH_INTERVAL_S` seconds of wall time and at the end of the run,
  so if the process is killed the ``.partial`` file holds every event up to about a
  second before, one complete object per line except perhaps the last. It is never
  deleted automatically; rename it to read it.
- Strict JSON. Compact separators, floats as JSON numbers, numpy scalars and arrays as
  plain numbers and lists, and NaN or infinity (not representable in JSON) as ``null``.

``hand`` events (one per sensor sample) are written only with ``hands: true``.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from reachflow import hookimpl
from reachflow.components import ComponentContext, ComponentError, Event, Output
from reachflow.files import fsync_folder
from reachflow.settings import Settings, option

FLUSH_INTERVAL_S = 1.0
"""Longest wall time between flushes of the temporary file (bounds what a crash loses)."""

PARTIAL_SUFFIX = ".partial"


class EventLog(Output):
    """Writes every event of the run to a JSON Lines file, atomically at close."""

    type_name = "event-log"
    description = "Writes the run's events to a file, one JSON object per line."

    class Settings(Settings):
        path: str = option(
            min_length=1,
            description=(
                "File to write (JSON Lines), relative to the workcell file's folder; "
                "missing folders are created and an existing file is replaced."
            ),
        )
        hands: bool = option(
            False, description="Also write a `hand` event for every sensor sample."
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.path: Path = context.resolve(self.settings.path)
        self._finished = False
        """Where the finished log goes."""
        self.partial_path: Path | None = None
        """The temporary file being written, while the log is open."""
        self._file: IO[str] | None = None
        self._last_flush = 0.0
        self.written = 0
        """Events written so far."""

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        if self._file is not None:
            return
        if self.path.is_dir():
            raise ComponentError(f"event log path {self.path} is a folder; give a file name")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd, partial = tempfile.mkstemp(
                prefix=f"{self.path.name}.", suffix=PARTIAL_SUFFIX, dir=self.path.parent
            )
        except OSError as exc:
            raise ComponentError(
                f"cannot write the event log in {self.path.parent}: {exc.strerror or exc}"
            ) from None
        os.chmod(partial, 0o644)  # mkstemp's 0600 would make the finished log private
        self.partial_path = Path(partial)
        self._file = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
        self._last_flush = time.monotonic()

    def close(self) -> None:
        """Finish the log: flush, fsync, rename over the target. Safe to call twice."""
        file, partial = self._file, self.partial_path
        if file is None or partial is None:
            return
        self._file = None
        self.partial_path = None
        try:
            file.flush()
            os.fsync(file.fileno())
        finally:
            file.close()
        if self.written == 0:  # the run never started: keep the previous log
            partial.unlink(missing_ok=True)
            return
        os.replace(partial, self.path)
        fsync_folder(self.path.parent)
        self._finished = True

    def files_written(self) -> list[Path]:
        return [self.path] if self._finished else []

    # ------------------------------------------------------------------ hooks

    @hookimpl
    def reachflow_event(self, event: Event) -> None:
        if event.get("type") == "hand" and not self.settings.hands:
            return
        file = self._writable()
        try:
            file.write(encode_event(event))
            file.write("\n")
            self.written += 1
            now = time.monotonic()
            if now - self._last_flush >= FLUSH_INTERVAL_S:
                file.flush()
                self._last_flush = now
        except OSError as exc:
            raise ComponentError(
                f"cannot write the event log {self.partial_path}: {exc.strerror or exc}"
            ) from None

    @hookimpl
    def reachflow_run_end(self, summary: Event) -> None:
        """Make everything so far durable; the rename waits for ``close()``."""
        file = self._writable()
        file.flush()
        os.fsync(file.fileno())
        self._last_flush = time.monotonic()

    def _writable(self) -> IO[str]:
        if self._file is None:
            raise ComponentError(f"event log {self.path} received an event while not open")
        return self._file


# --------------------------------------------------------------------------- encoding


def encode_event(event: Mapping[str, Any]) -> str:
    """One event as compact, strict JSON (no NaN; numpy values as plain JSON)."""
    try:
        return _dumps(event)
    except ValueError:  # NaN or infinity somewhere: rare, so only then walk the event
        return _dumps(_finite_only(event))
    except TypeError as exc:
        raise ComponentError(
            f"event {event.get('type')!r} at t={event.get('t')} cannot be written as JSON: {exc}"
        ) from None


def _dumps(value: Any) -> str:
    return json.dumps(
        value, separators=(",", ":"), ensure_ascii=False, allow_nan=False, default=_plain
    )


def _plain(value: Any) -> Any:
    """numpy scalars and arrays (and anything else with ``tolist``) as plain values."""
    tolist = getattr(value, "tolist", None)
    if tolist is not None:
        return tolist()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, (set, frozenset)):
        return sorted(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _finite_only(value: Any) -> Any:
    """A copy with every NaN or infinity replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {key: _finite_only(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_only(item) for item in value]
    if hasattr(value, "tolist"):
        return _finite_only(value.tolist())
    return value


