"""The ``replay`` sensor type: plays a recording back on the run's clock.

One type, several recording formats chosen by which option is given. Today that is
``positions:`` (a CSV of hand positions, :mod:`reachflow_replay.positions`); ``bag:``
and ``frames:`` (RGB-D recordings) are meant to join it as further entries of
:data:`RECORDINGS`, each a reader with the same ``scan`` / ``first_time`` / ``samples``
methods.

A replay runs on a :class:`~reachflow.clock.SimulatedClock` that starts at the file's
first time: as fast as the CPU allows, or paced to wall time with ``realtime: true``.
"""

from __future__ import annotations

from collections.abc import Generator, Iterator, Mapping
from typing import TYPE_CHECKING, Any

from reachflow.components import ComponentContext, ComponentError, Source
from reachflow.samples import HandSample
from reachflow_replay.positions import PositionsFile, ScanSummary, Window

if TYPE_CHECKING:
    from reachflow.clock import Clock

RECORDINGS = ("positions",)
"""Options that name a recording, one of which a replay needs (``bag``, ``frames`` later)."""


class ReplaySource(Source):
    """Replays recorded hand positions as if a sensor were producing them."""

    type_name = "replay"
    kind = "sensor"
    produces = "positions"
    description = "Replays a recording: hand positions from a CSV file (t,x,y,z)."
    options_schema: dict[str, Any] = {
        "type": "object",
        "properties": {
            "positions": {
                "type": "string",
                "minLength": 1,
                "description": (
                    "CSV of hand positions with the header t,x,y,z: t in seconds, x,y,z in "
                    "metres in the workcell frame, x,y,z all empty where the hand was lost. "
                    "Relative to the workcell file's folder."
                ),
            },
            "realtime": {
                "type": "boolean",
                "default": False,
                "description": (
                    "Pace the replay to wall time. Default false: as fast as the CPU allows, "
                    "with the same events."
                ),
            },
            "start_s": {
                "type": "number",
                "description": "Replay only samples with t >= start_s (seconds, file time).",
            },
            "end_s": {
                "type": "number",
                "description": "Replay only samples with t <= end_s (seconds, file time).",
            },
        },
        "required": ["positions"],
    }

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.summary: ScanSummary | None = None
        """What ``open()`` found in the file (samples, lost, first and last time)."""
        self._reader: PositionsFile | None = None
        self._stream: Generator[HandSample, None, None] | None = None

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        """Check the whole recording before anything starts moving.

        Measured on a 1-hour 30 Hz file (108 000 lines): well under a second (see the
        plugin's README), so a full check costs less than a robot's first motion and a
        broken line 90 000 fails the run before it starts.
        """
        reader = self._recording()
        summary = reader.scan()
        if summary.samples == 0:
            raise _nothing_to_replay(reader)
        self.summary = summary

    def close(self) -> None:
        if self._stream is not None:
            self._stream.close()  # releases the open file of an unfinished replay
            self._stream = None

    # ------------------------------------------------------------------ Source

    def make_clock(self) -> Clock:
        """A simulated clock starting at the first sample; paced to wall time if realtime.

        Works before ``open()`` (the run graph asks for the clock first): it then reads
        the file only as far as the first sample of the window.
        """
        from reachflow.clock import SimulatedClock

        first = self.summary.first_t if self.summary is not None else None
        if first is None:
            reader = self._recording()
            first = reader.first_time()
            if first is None:
                raise _nothing_to_replay(reader)
        pace = 1.0 if self.options.get("realtime", False) else None
        return SimulatedClock(start=first, pace=pace)

    def samples(self) -> Iterator[HandSample]:
        """Stream the recording; a line that became invalid since ``open()`` still raises."""
        self.close()
        self._stream = self._recording().samples()
        return self._stream

    # ------------------------------------------------------------------ helpers

    def _recording(self) -> PositionsFile:
        if self._reader is None:
            self._reader = self._make_reader()
        return self._reader

    def _make_reader(self) -> PositionsFile:
        given = [name for name in RECORDINGS if self.options.get(name)]
        if len(given) != 1:
            names = ", ".join(f"{name}:" for name in RECORDINGS)
            raise ComponentError(f"give exactly one recording ({names}); got {len(given)}")
        start_s = self.options.get("start_s")
        end_s = self.options.get("end_s")
        if start_s is not None and end_s is not None and end_s < start_s:
            raise ComponentError(
                f"end_s ({end_s:g}) is before start_s ({start_s:g}); "
                "swap them or drop one to replay to the end"
            )
        label = str(self.options["positions"])
        path = self.context.resolve(label)
        return PositionsFile(path, label=label, window=Window(start_s, end_s))


def _nothing_to_replay(reader: PositionsFile) -> ComponentError:
    window = reader.window.describe()
    where = f" between {window}" if window else ""
    return ComponentError(
        f"{reader.label} has no samples{where}; nothing to replay "
        "(check the file, or the start_s/end_s window)"
    )
