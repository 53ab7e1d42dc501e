"""``reachflow record WORKCELL OUT``: save what the workcell's sensor delivers.

A frame source (Kinect, a bag, the simulator's camera) is saved as an RGB-D recording
folder (:mod:`reachflow.perception.recording`) that ``sensor: {type: replay, frames:
OUT}`` replays; a source of hand positions as a positions CSV that ``sensor: {type:
replay, positions: OUT}`` replays.

Recording is a run of the workcell like ``reachflow run --no-predict`` (the tracker,
the pose model and, unless ``use_robot`` is off, the robot work as usual, so a simulated
operator has its scene and a live session can be watched), with a tap on the sensor
that saves every frame or sample it delivers, before the pose model sees it. It stops
at ``duration_s`` seconds of the sensor's own time, at ``max_count`` frames or
samples, when the data ends, or on Ctrl-C; what was recorded until then is kept (the
frame index is committed as it goes, the CSV is written atomically at the end).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reachflow.files import atomic_write
from reachflow.host import PluginHost
from reachflow.perception.frames import Frame
from reachflow.samples import HandSample
from reachflow.sensing import SensingError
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
    summary: dict[str, Any]
    """The run's summary event."""


class _Limit:
    """Stops at a duration of the data's own time or a count, whichever comes first."""

    def __init__(self, duration_s: float | None, max_count: int | None) -> None:
        self.duration_s, self.max_count = duration_s, max_count
        self.first_t: float | None = None
        self.last_t = 0.0
        self.count = 0
        self.ended_by = "data ended"

    def past_duration(self, t: float) -> bool:
        """True when data at ``t`` lies beyond the duration (checked before saving it)."""
        if (
            self.duration_s is not None
            and self.first_t is not None
            and t - self.first_t > self.duration_s
        ):
            self.ended_by = "duration reached"
            return True
        return False

    def saved(self, t: float) -> bool:
        """Count data saved at ``t``; True when the count limit is reached."""
        if self.first_t is None:
            self.first_t = t
        self.last_t = t
        self.count += 1
        if self.max_count is not None and self.count >= self.max_count:
            self.ended_by = "count reached"
            return True
        return False

    @property
    def span_s(self) -> float:
        return 0.0 if self.first_t is None else self.last_t - self.first_t


class _RecordingTap:
    """Saves what passes through and ends the data at the limit (see :class:`SourceTap`)."""

    def __init__(self, out: Path, sensor_type: str, limit: _Limit) -> None:
        self.out = out
        self.sensor_type = sensor_type
        self.limit = limit
        self.kind = "positions"
        self._rows: list[str] | None = None

    def frames(self, frames: Iterator[Frame]) -> Iterator[Frame]:
        from reachflow.perception.recording import FrameRecorder

        self.kind = "frames"
        with FrameRecorder(self.out, sensor_type=self.sensor_type) as recorder:
            for frame in frames:
                if self.limit.past_duration(frame.t):
                    return
                recorder.write(frame)
                done = self.limit.saved(frame.t)
                yield frame
                if done:
                    return

    def samples(self, samples: Iterator[HandSample]) -> Iterator[HandSample]:
        self._rows = rows = [CSV_HEADER]
        for sample in samples:
            if self.limit.past_duration(sample.t):
                return
            rows.append(_csv_row(sample))
            done = self.limit.saved(sample.t)
            yield sample
            if done:
                return

    def finish(self) -> None:
        """Write the positions CSV (frames were written as they came)."""
        if self._rows is None:
            return
        with atomic_write(self.out, text=True) as stream:
            stream.write("\n".join(self._rows) + "\n")


def record(
    workcell: Workcell,
    host: PluginHost,
    out: Path,
    *,
    duration_s: float | None = None,
    max_count: int | None = None,
    use_robot: bool = True,
    event_logs: list[Path] | None = None,
    observers: list[object] | None = None,
) -> RecordResult:
    """Record the workcell's sensor into ``out``; see the module docstring."""
    from reachflow.run import Run, RunOptions

    _refuse_existing(out)
    limit = _Limit(duration_s, max_count)
    tap = _RecordingTap(out, workcell.sensor.type, limit)
    options = RunOptions(
        predict=False,
        save_library=False,
        use_robot=use_robot,
        event_logs=list(event_logs or []),
        tap=tap,
        observers=list(observers or []),
    )
    summary = Run(workcell, host, options).execute()
    if summary.get("interrupted"):
        limit.ended_by = "interrupted"
    tap.finish()
    return RecordResult(out, tap.kind, limit.count, limit.span_s, limit.ended_by, summary)


def _refuse_existing(out: Path) -> None:
    """Never overwrite: a file, or a folder with anything in it, is refused."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise SensingError(
            f"{out}: exists; a recording is never overwritten (choose a new name)"
        )
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise SensingError(f"cannot write {out}: the folder {folder} does not exist; create it")


def _csv_row(sample: HandSample) -> str:
    """One CSV line in the positions-replay contract: empty x, y, z for a lost hand."""
    if sample.position is None:
        return f"{sample.t:.6f},,,"
    x, y, z = sample.position
    return f"{sample.t:.6f},{x:.5f},{y:.5f},{z:.5f}"
