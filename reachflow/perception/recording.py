"""The RGB-D recording format: what ``reachflow record`` writes and ``replay`` replays.

A recording is a folder::

    recording.json        the index: format, version, sensor type, frame count, size,
                          intrinsics (when known), created, complete
    frames.csv            index,seq,t: one row per frame, in order
    000000-color.png      8-bit RGB colour (PNG keeps it lossless)
    000000-depth.png      16-bit depth in millimetres, 0 = no reading
    000001-color.png ...

Lossless PNG, not a video codec: a replay must give the pose model and the localizer
exactly the pixels and millimetres the sensor gave, or a replay would not reproduce a
run. ``index`` names the image files (0, 1, 2 … with no gaps); ``seq`` is the sensor's
own frame counter (:attr:`Frame.seq`), so gaps in it show frames the sensor or the
recorder skipped; ``t`` is :attr:`Frame.t` as recorded, and a replay keeps it.

Crash safety: ``recording.json`` is the commit point. Images and rows are appended as
frames arrive; every ``commit_every`` frames (and at :meth:`FrameRecorder.close`) they
are fsynced and ``recording.json`` is replaced atomically with the new count. A reader
trusts exactly ``frames`` rows and ignores anything after them (the half-written tail
of a crash), so a crash loses at most the frames since the last commit.

OpenCV (``cv2``) encodes and decodes the PNGs; it is imported on first use (the
``reachflow-replay`` plugin depends on ``opencv-python-headless``).
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from pathlib import Path
from types import ModuleType, TracebackType
from typing import IO, Any

import numpy as np

from reachflow.components import ComponentError
from reachflow.files import atomic_write, fsync_folder
from reachflow.perception.frames import Frame
from reachflow.perception.projection import PinholeIntrinsics

FORMAT_NAME = "reachflow-rgbd"
FORMAT_VERSION = 1
INDEX_FILE = "recording.json"
TIMES_FILE = "frames.csv"
TIMES_HEADER = ("index", "seq", "t")
COLOR_SUFFIX = "-color.png"
DEPTH_SUFFIX = "-depth.png"
PNG_STRATEGY_RLE = 3
"""zlib's Z_RLE (OpenCV's IMWRITE_PNG_STRATEGY_RLE)."""
COMMIT_EVERY = 10
"""Frames between commits: at 30 Hz a crash loses at most a third of a second."""

_INTRINSIC_KEYS = ("fx", "fy", "cx", "cy", "width", "height")


class RecordingError(ComponentError):
    """A recording cannot be written or read; the message names the file and the fix."""


@dataclass(frozen=True)
class RecordingInfo:
    """What ``recording.json`` says about a recording."""

    folder: Path
    sensor_type: str
    frames: int
    size: tuple[int, int] | None
    """(width, height) of every frame; None for a recording with no frames."""
    intrinsics: PinholeIntrinsics | None
    created: str
    """When recording started, ISO 8601 in UTC."""
    complete: bool
    """False when the recorder never closed (a crash): the ``frames`` frames are whole."""
    version: int = FORMAT_VERSION
    first_t: float | None = None
    """The first frame's time (None without frames)."""
    last_t: float | None = None


def color_path(folder: Path, index: int) -> Path:
    return folder / f"{index:06d}{COLOR_SUFFIX}"


def depth_path(folder: Path, index: int) -> Path:
    return folder / f"{index:06d}{DEPTH_SUFFIX}"


# --------------------------------------------------------------------------- writing


class FrameRecorder:
    """Writes frames into a new recording folder; use it as a context manager.

    ``sensor_type`` is the workcell's sensor ``type`` (kept for the record).
    ``intrinsics`` are the sensor's own, if known; otherwise the first frame's
    :attr:`Frame.intrinsics` are kept. The folder must not exist or be empty: a
    recording is never overwritten.
    """

    def __init__(
        self,
        folder: str | Path,
        *,
        sensor_type: str,
        intrinsics: PinholeIntrinsics | None = None,
        commit_every: int = COMMIT_EVERY,
    ) -> None:
        if commit_every < 1:
            raise ValueError("commit_every must be at least 1")
        self.folder = Path(folder)
        self.sensor_type = sensor_type
        self.intrinsics = intrinsics
        self.count = 0
        """Frames written so far."""
        self._commit_every = commit_every
        self._size: tuple[int, int] | None = None
        self._last_t = -math.inf
        self._unsynced: list[Path] = []
        self._pool: ThreadPoolExecutor | None = None
        self._created = datetime.now(UTC).isoformat(timespec="seconds").replace("+00:00", "Z")
        self._cv2 = _opencv("write")
        _prepare_empty_folder(self.folder)
        try:
            self._times: IO[str] | None = open(  # noqa: SIM115 - kept open until close()
                self.folder / TIMES_FILE, "w", encoding="utf-8", newline=""
            )
            self._times.write(",".join(TIMES_HEADER) + "\n")
        except OSError as exc:
            raise RecordingError(f"cannot write to {self.folder}: {exc.strerror or exc}") from None
        self._commit(complete=False)

    def __enter__(self) -> FrameRecorder:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def closed(self) -> bool:
        return self._times is None

    def write(self, frame: Frame) -> None:
        """Append one frame. Every frame must have the first frame's size; ``t`` must not
        go backwards."""
        if self._times is None:
            raise RecordingError(f"{self.folder}: the recording is closed; start a new one")
        rgb, depth = frame.rgb, frame.depth_mm
        if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
            raise RecordingError(
                f"frame {self.count}: colour is {rgb.dtype} {rgb.shape}; expected uint8 (H, W, 3)"
            )
        if depth.dtype != np.uint16 or depth.shape != rgb.shape[:2]:
            raise RecordingError(
                f"frame {self.count}: depth is {depth.dtype} {depth.shape}; expected uint16 "
                f"{rgb.shape[:2]} (millimetres, registered to the colour image)"
            )
        size = (int(rgb.shape[1]), int(rgb.shape[0]))
        if self._size is not None and size != self._size:
            raise RecordingError(
                f"frame {self.count} is {size[0]}x{size[1]}; this recording's frames are "
                f"{self._size[0]}x{self._size[1]}"
            )
        if not math.isfinite(frame.t) or frame.t < self._last_t:
            raise RecordingError(
                f"frame {self.count}: t={frame.t} is not a finite time at or after the "
                f"previous frame's ({self._last_t:g})"
            )
        index = self.count
        bgr = self._cv2.cvtColor(np.ascontiguousarray(rgb), self._cv2.COLOR_RGB2BGR)
        # OpenCV releases the GIL while encoding: depth encodes on a helper thread while
        # colour encodes here, which nearly halves the time per frame on two cores.
        depth_written = self._helper().submit(
            self._write_png, depth_path(self.folder, index), np.ascontiguousarray(depth)
        )
        try:
            self._write_png(color_path(self.folder, index), bgr)
        finally:
            depth_written.result()
        self._times.write(f"{index},{int(frame.seq)},{frame.t!r}\n")
        self._size = size
        self._last_t = frame.t
        if self.intrinsics is None and frame.intrinsics is not None:
            self.intrinsics = frame.intrinsics
        self.count += 1
        if self.count % self._commit_every == 0:
            self._commit(complete=False)

    def close(self) -> None:
        """Commit every frame written and mark the recording complete; safe to repeat."""
        if self._times is None:
            return
        try:
            self._commit(complete=True)
        finally:
            self._times.close()
            self._times = None
            if self._pool is not None:
                self._pool.shutdown()
                self._pool = None

    # ------------------------------------------------------------------ helpers

    def _helper(self) -> ThreadPoolExecutor:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="recorder")
        return self._pool

    def _write_png(self, path: Path, image: np.ndarray) -> None:
        # Fast settings: a live sensor delivers 30 frames a second. Level 1 with run-length
        # encoding is about as small as the default (level 3) on sensor images, in less time.
        cv2 = self._cv2
        params = [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_STRATEGY, PNG_STRATEGY_RLE]
        ok, encoded = cv2.imencode(".png", image, params)
        if not ok:
            raise RecordingError(f"{path}: OpenCV could not encode the image as PNG")
        try:
            path.write_bytes(encoded.tobytes())
        except OSError as exc:
            raise RecordingError(f"cannot write {path}: {exc.strerror or exc}") from None
        self._unsynced.append(path)

    def _commit(self, *, complete: bool) -> None:
        """Make every frame so far durable, then publish the count (the commit point)."""
        assert self._times is not None
        try:
            self._times.flush()
            os.fsync(self._times.fileno())
            for path in self._unsynced:
                _fsync_file(path)
            self._unsynced.clear()
            fsync_folder(self.folder)
            with atomic_write(self.folder / INDEX_FILE, text=True) as stream:
                json.dump(self._index(complete), stream, indent=2)
                stream.write("\n")
        except OSError as exc:
            raise RecordingError(f"cannot write to {self.folder}: {exc.strerror or exc}") from None

    def _index(self, complete: bool) -> dict[str, Any]:
        k = self.intrinsics
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "sensor_type": self.sensor_type,
            "frames": self.count,
            "complete": complete,
            "created": self._created,
            "size": list(self._size) if self._size is not None else None,
            "intrinsics": (
                {key: getattr(k, key) for key in _INTRINSIC_KEYS} if k is not None else None
            ),
            "color": f"NNNNNN{COLOR_SUFFIX}: 8-bit RGB",
            "depth": f"NNNNNN{DEPTH_SUFFIX}: 16-bit millimetres, 0 = no reading",
        }


def _prepare_empty_folder(folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise RecordingError(f"{folder} is a file; give a new folder to record into")
    if folder.is_dir() and any(folder.iterdir()):
        raise RecordingError(
            f"{folder} is not empty; record into a new or empty folder "
            "(a recording is never overwritten)"
        )
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RecordingError(f"cannot create {folder}: {exc.strerror or exc}") from None


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


# --------------------------------------------------------------------------- reading


def read_recording(
    folder: str | Path, *, start_s: float | None = None, end_s: float | None = None
) -> tuple[RecordingInfo, Iterator[Frame]]:
    """Check a recording's index and files; return its info and a lazy frame stream.

    Everything but the image contents is checked here (index, rows, that every image
    file exists), so a damaged recording fails before a run starts; each image is
    decoded (and checked) only when its frame is reached. ``start_s`` / ``end_s`` keep
    only frames with ``start_s <= t <= end_s``; the others are never decoded. The info
    describes the whole recording.
    """
    folder = Path(folder)
    info = _read_index(folder)
    rows = _read_times(folder, info.frames)
    if rows:
        info = replace(info, first_t=rows[0][2], last_t=rows[-1][2])
    rows = [
        row
        for row in rows
        if (start_s is None or row[2] >= start_s) and (end_s is None or row[2] <= end_s)
    ]
    for index, _, _ in rows:
        for path in (color_path(folder, index), depth_path(folder, index)):
            if not path.is_file():
                raise RecordingError(
                    f"{path} is missing: the recording is damaged (recording.json lists "
                    f"{info.frames} frames)"
                )
    return info, _frames(info, rows)


def _frames(info: RecordingInfo, rows: list[tuple[int, int, float]]) -> Iterator[Frame]:
    cv2 = _opencv("read")
    for index, seq, t in rows:
        rgb = _read_color(cv2, color_path(info.folder, index), info.size)
        depth = _read_depth(cv2, depth_path(info.folder, index), info.size)
        yield Frame(t, rgb, depth, info.intrinsics, seq)


def _read_index(folder: Path) -> RecordingInfo:
    if not folder.exists():
        raise RecordingError(
            f"recording folder {folder} does not exist "
            "(relative paths resolve against the workcell file's folder)"
        )
    if not folder.is_dir():
        raise RecordingError(
            f"{folder} is a file; a recording is a folder with {INDEX_FILE} "
            "(ROS bags go under bag:, not frames:)"
        )
    path = folder / INDEX_FILE
    if not path.is_file():
        raise RecordingError(
            f"{folder} has no {INDEX_FILE}: not a reachflow recording "
            "(make one with `reachflow record`)"
        )
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise RecordingError(f"{path} is not UTF-8 text: the index is damaged") from None
    except json.JSONDecodeError as exc:
        raise RecordingError(
            f"{path}:{exc.lineno}: not valid JSON ({exc.msg}): the index is damaged"
        ) from None
    except OSError as exc:
        raise RecordingError(f"cannot read {path}: {exc.strerror or exc}") from None
    if not isinstance(data, dict):
        raise RecordingError(f"{path}: expected a JSON object; the index is damaged")
    if data.get("format") != FORMAT_NAME:
        raise RecordingError(
            f"{path}: format is {data.get('format')!r}; expected {FORMAT_NAME!r} "
            "(not a reachflow recording)"
        )
    version = data.get("version")
    if not _is_int(version):
        raise RecordingError(f"{path}: version is {version!r}; expected {FORMAT_VERSION}")
    if version > FORMAT_VERSION:
        raise RecordingError(
            f"{path}: version {version} was written by a newer reachflow; this one reads "
            f"version {FORMAT_VERSION}: upgrade reachflow"
        )
    if version != FORMAT_VERSION:
        raise RecordingError(
            f"{path}: version {version} is not supported; expected {FORMAT_VERSION}"
        )
    frames = data.get("frames")
    if not _is_int(frames) or frames < 0:
        raise RecordingError(f"{path}: frames is {frames!r}; expected a count >= 0")
    return RecordingInfo(
        folder=folder,
        sensor_type=str(data.get("sensor_type", "")),
        frames=frames,
        size=_size(path, data.get("size"), frames),
        intrinsics=_intrinsics(path, data.get("intrinsics")),
        created=str(data.get("created", "")),
        complete=data.get("complete") is True,
        version=version,
    )


def _size(path: Path, value: Any, frames: int) -> tuple[int, int] | None:
    if value is None and frames == 0:
        return None
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(_is_int(v) and v > 0 for v in value)
    ):
        raise RecordingError(f"{path}: size is {value!r}; expected [width, height] in pixels")
    return int(value[0]), int(value[1])


def _intrinsics(path: Path, value: Any) -> PinholeIntrinsics | None:
    if value is None:
        return None
    try:
        if not isinstance(value, dict):
            raise TypeError
        numbers = {key: value[key] for key in _INTRINSIC_KEYS}
        if not all(_is_number(v) for v in numbers.values()):
            raise TypeError
        return PinholeIntrinsics(
            float(numbers["fx"]),
            float(numbers["fy"]),
            float(numbers["cx"]),
            float(numbers["cy"]),
            int(numbers["width"]),
            int(numbers["height"]),
        )
    except (KeyError, TypeError):
        raise RecordingError(
            f"{path}: intrinsics is {value!r}; expected null or numbers "
            f"{', '.join(_INTRINSIC_KEYS)}"
        ) from None


def _read_times(folder: Path, frames: int) -> list[tuple[int, int, float]]:
    """The first ``frames`` rows of frames.csv; rows after them are an uncommitted tail."""
    path = folder / TIMES_FILE
    label = f"{folder / TIMES_FILE}"
    rows: list[tuple[int, int, float]] = []
    try:
        stream = open(path, encoding="utf-8", newline="")  # noqa: SIM115 - closed below
    except FileNotFoundError:
        raise RecordingError(f"{label} is missing: the recording is damaged") from None
    except OSError as exc:
        raise RecordingError(f"cannot read {label}: {exc.strerror or exc}") from None
    with stream:
        reader = csv.reader(stream)
        try:
            header = next(reader, None)
            if header is None or tuple(h.strip() for h in header) != TIMES_HEADER:
                raise RecordingError(
                    f"{label}:1: header is {','.join(header or [])!r}; expected "
                    f"{','.join(TIMES_HEADER)!r}"
                )
            previous = -math.inf
            for row in reader:
                if len(rows) == frames:
                    break
                line = reader.line_num
                index, seq, t = _row(label, line, row)
                if index != len(rows):
                    raise RecordingError(
                        f"{label}:{line}: index {index}; expected {len(rows)} (frames are "
                        "numbered from 0 without gaps)"
                    )
                if t < previous:
                    raise RecordingError(
                        f"{label}:{line}: t={t:g} is earlier than the previous frame's "
                        f"({previous:g})"
                    )
                previous = t
                rows.append((index, seq, t))
        except UnicodeDecodeError:
            raise RecordingError(f"{label} is not UTF-8 text: the recording is damaged") from None
        except csv.Error as exc:
            raise RecordingError(f"{label}:{reader.line_num}: not valid CSV ({exc})") from None
    if len(rows) < frames:
        raise RecordingError(
            f"{label} has {len(rows)} frames but {INDEX_FILE} says {frames}: "
            "the recording is damaged"
        )
    return rows


def _row(label: str, line: int, row: list[str]) -> tuple[int, int, float]:
    if len(row) != len(TIMES_HEADER):
        raise RecordingError(
            f"{label}:{line}: {len(row)} columns; expected {len(TIMES_HEADER)} "
            f"({','.join(TIMES_HEADER)})"
        )
    try:
        index, seq, t = int(row[0]), int(row[1]), float(row[2])
    except ValueError:
        raise RecordingError(
            f"{label}:{line}: {','.join(row)!r} is not index,seq,t (two integers and seconds)"
        ) from None
    if not math.isfinite(t):
        raise RecordingError(f"{label}:{line}: t={row[2]} is not a finite number")
    return index, seq, t


def _read_color(cv2: ModuleType, path: Path, size: tuple[int, int] | None) -> np.ndarray:
    image = _decode(cv2, path)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise RecordingError(
            f"{path}: {_describe(image)}; expected an 8-bit RGB PNG: the recording is damaged"
        )
    _check_size(path, image, size)
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def _read_depth(cv2: ModuleType, path: Path, size: tuple[int, int] | None) -> np.ndarray:
    image = _decode(cv2, path)
    if image.dtype != np.uint16 or image.ndim != 2:
        raise RecordingError(
            f"{path}: {_describe(image)}; expected a 16-bit single-channel PNG (millimetres): "
            "the recording is damaged"
        )
    _check_size(path, image, size)
    return image


def _decode(cv2: ModuleType, path: Path) -> np.ndarray:
    try:
        data = np.fromfile(path, dtype=np.uint8)
    except OSError as exc:
        raise RecordingError(f"cannot read {path}: {exc.strerror or exc}") from None
    image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if image is None:
        raise RecordingError(f"{path} cannot be decoded as PNG: the recording is damaged")
    return image


def _check_size(path: Path, image: np.ndarray, size: tuple[int, int] | None) -> None:
    if size is not None and (image.shape[1], image.shape[0]) != size:
        raise RecordingError(
            f"{path} is {image.shape[1]}x{image.shape[0]}; {INDEX_FILE} says "
            f"{size[0]}x{size[1]}: the recording is damaged"
        )


def _describe(image: np.ndarray) -> str:
    channels = 1 if image.ndim == 2 else image.shape[2]
    bits = image.dtype.itemsize * 8
    return f"{bits}-bit with {channels} channel{'s' if channels != 1 else ''}"


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _opencv(purpose: str) -> ModuleType:
    try:
        import cv2
    except ImportError:
        raise RecordingError(
            f"to {purpose} RGB-D recordings reachflow needs OpenCV: install the "
            "reachflow-replay plugin (or `pip install opencv-python-headless`)"
        ) from None
    return cv2
