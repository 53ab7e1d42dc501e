"""``reachflow record WORKCELL OUT``: save what the workcell's sensor delivers.

A frame source (Kinect, a bag, the simulator's camera) is saved as an RGB-D recording
folder (:mod:`reachflow.perception.recording`) that ``sensor: {type: replay, frames:
OUT}`` replays; a source of hand positions as a positions CSV that ``sensor: {type:
replay, positions: OUT}`` replays. Recording stops at ``--duration`` seconds of the
sensor's own time, at ``--frames`` frames or samples, when the data ends, or on Ctrl-C;
what was recorded until then is kept (the frame index is committed as it goes, the CSV
is written atomically at the end).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reachflow.components import ComponentError, Source
from reachflow.files import atomic_write
from reachflow.host import PluginHost
from reachflow.samples import HandSample
from reachflow.sensing import SensingError, build_sensor, open_component, start_component
from reachflow.workcell.model import Workcell

CSV_HEADER = "t,x,y,z"


@dataclass(frozen=True)
class RecordResult:
    """What was written: where, how much, and why recording stopped."""

    path: Path
    kind: str
    """``frames`` (a recording folder) or ``positions`` (a CSV file)."""
    count: int
    duration_s: float
    ended_by: str


def record(
    workcell: Workcell,
    host: PluginHost,
    out: Path,
    *,
    duration_s: float | None = None,
    max_count: int | None = None,
    on_event: Callable[[dict[str, Any]], None] | None = None,
) -> RecordResult:
    """Record the workcell's sensor into ``out``; see the module docstring."""
    with contextlib.ExitStack() as stack:
        sensor, clock = build_sensor(workcell, host)

        def emit(type: str, **fields: Any) -> dict[str, Any]:
            event = {"t": clock.now(), "type": type, **fields}
            if on_event is not None:
                on_event(event)
            return event

        sensor.context.emit = emit
        if sensor.produces == "frames":
            _refuse_existing(out, folder=True)
        else:
            _refuse_existing(out, folder=False)
        open_component(stack, sensor)
        start_component(sensor)
        stack.callback(sensor.stop)
        writer = _frames if sensor.produces == "frames" else _positions
        try:
            return writer(sensor, workcell, out, duration_s, max_count)
        except ComponentError as exc:
            raise SensingError(f"sensor: {exc}") from exc


def _refuse_existing(out: Path, *, folder: bool) -> None:
    if folder and out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise SensingError(
            f"{out}: exists and is not an empty folder; a recording is never overwritten "
            "(choose a new folder name)"
        )
    if not folder and out.exists():
        raise SensingError(f"{out}: exists; a recording is never overwritten (choose a new name)")


class _Limit:
    """Stops at a duration of the data's own time or a count, whichever comes first."""

    def __init__(self, duration_s: float | None, max_count: int | None) -> None:
        self.duration_s, self.max_count = duration_s, max_count
        self.first_t: float | None = None
        self.last_t = 0.0
        self.count = 0

    def past_duration(self, t: float) -> bool:
        """True when a sample at ``t`` lies beyond the duration (checked before writing)."""
        return (
            self.duration_s is not None
            and self.first_t is not None
            and t - self.first_t > self.duration_s
        )

    def written(self, t: float) -> bool:
        """Count a written sample at ``t``; True when the count limit is reached."""
        if self.first_t is None:
            self.first_t = t
        self.last_t = t
        self.count += 1
        return self.max_count is not None and self.count >= self.max_count

    @property
    def span_s(self) -> float:
        return 0.0 if self.first_t is None else self.last_t - self.first_t


def _frames(
    sensor: Source, workcell: Workcell, out: Path, duration_s: float | None, max_count: int | None
) -> RecordResult:
    from reachflow.perception.recording import FrameRecorder

    limit = _Limit(duration_s, max_count)
    ended_by = "data ended"
    with FrameRecorder(out, sensor_type=workcell.sensor.type) as recorder:
        try:
            for frame in sensor.frames():
                if limit.past_duration(frame.t):
                    ended_by = "duration reached"
                    break
                recorder.write(frame)
                if limit.written(frame.t):
                    ended_by = "count reached"
                    break
        except KeyboardInterrupt:
            ended_by = "interrupted"
    return RecordResult(out, "frames", limit.count, limit.span_s, ended_by)


def _positions(
    sensor: Source, workcell: Workcell, out: Path, duration_s: float | None, max_count: int | None
) -> RecordResult:
    limit = _Limit(duration_s, max_count)
    ended_by = "data ended"
    rows: list[str] = [CSV_HEADER]
    samples: Iterator[HandSample] = sensor.samples()
    try:
        for sample in samples:
            if limit.past_duration(sample.t):
                ended_by = "duration reached"
                break
            rows.append(_csv_row(sample))
            if limit.written(sample.t):
                ended_by = "count reached"
                break
    except KeyboardInterrupt:
        ended_by = "interrupted"
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise SensingError(f"cannot write {out}: the folder {folder} does not exist; create it")
    with atomic_write(out, text=True) as stream:
        stream.write("\n".join(rows) + "\n")
    return RecordResult(out, "positions", limit.count, limit.span_s, ended_by)


def _csv_row(sample: HandSample) -> str:
    """One CSV line in the positions-replay contract: empty x, y, z for a lost hand."""
    if sample.position is None:
        return f"{sample.t:.6f},,,"
    x, y, z = sample.position
    return f"{sample.t:.6f},{x:.5f},{y:.5f},{z:.5f}"
