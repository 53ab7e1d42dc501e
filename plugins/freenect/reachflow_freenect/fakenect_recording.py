"""Writes fakenect recordings from synthetic frames, to test the Kinect path without one.

fakenect (Debian's libfreenect-bin) is a libfreenect that replays a folder instead of
reading a device: ``INDEX.txt`` lists one file per line, in order, named
``<kind>-<record time s>-<device timestamp>.<ext>``; ``r`` files are PPM (``P6 640 480
255``), ``d`` files are PGM (``P5 640 480 65535``) holding 11-bit raw disparity as
little-endian ``uint16`` (fakenect copies the bytes as they are, so this is host order
on x86, as ``fakenect-record`` writes it). The header must be one line. fakenect sleeps
between lines by the differences of their record times, so a recording plays at the
pace it was recorded; it does not loop, and it ends the process (``exit(1)``) when
``INDEX.txt`` is missing.

Depth is given in millimetres and written as the raw value libfreenect's conversion
maps back nearest to it (:func:`reachflow_freenect.depth.mm_to_raw`).

``python -m reachflow_freenect.fakenect_recording FOLDER`` writes a demo recording.
"""

from __future__ import annotations

import argparse
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from reachflow.api import atomic_write
from reachflow_freenect.depth import TYPICAL_KINECT_V1, DepthCalibration, mm_to_raw

WIDTH, HEIGHT = 640, 480
FPS = 30.0
TICKS_PER_FRAME = 1_000_000
"""Device timestamp step per frame in generated recordings (the source learns the
period from the timestamps, so any step works)."""


@dataclass(frozen=True)
class SceneFrame:
    """One synthetic RGB-D frame: colour and registered depth in millimetres."""

    rgb: np.ndarray
    depth_mm: np.ndarray


@dataclass(frozen=True)
class Entry:
    """One line of ``INDEX.txt`` and the file it names."""

    kind: str
    """``r`` (colour) or ``d`` (depth)."""
    record_s: float
    timestamp: int
    image: np.ndarray
    """RGB ``uint8`` (480, 640, 3) for ``r``; raw ``uint16`` (480, 640) for ``d``."""

    @property
    def name(self) -> str:
        ext = "ppm" if self.kind == "r" else "pgm"
        return f"{self.kind}-{self.record_s:.6f}-{self.timestamp % (1 << 32)}.{ext}"


def box_scene(
    count: int,
    *,
    wall_mm: int = 1200,
    box_mm: int = 800,
    box_size: tuple[int, int] = (120, 100),
    start_column: int = 40,
    step_px: int = 12,
) -> list[SceneFrame]:
    """A wall facing the sensor at ``wall_mm`` and a box nearer, moving right.

    Frame ``i`` has the box's left edge at column ``start_column + step_px * i`` (the
    same columns in colour and depth, which lets a test tell frames apart), a wall whose
    colour is ``(i, 255 - i, 128)`` (``i`` < 256) and a pure green box. Depth is z-depth
    in millimetres, registered to the colour image, the top two rows without reading.
    """
    width, height = box_size
    top = (HEIGHT - height) // 2
    frames = []
    for i in range(count):
        left = start_column + step_px * i
        if left + width > WIDTH:
            raise ValueError(f"frame {i}: the box leaves the image; use fewer frames")
        rgb = np.empty((HEIGHT, WIDTH, 3), np.uint8)
        rgb[...] = (i % 256, 255 - i % 256, 128)
        rgb[top : top + height, left : left + width] = (0, 255, 0)
        depth = np.full((HEIGHT, WIDTH), wall_mm, np.uint16)
        depth[top : top + height, left : left + width] = box_mm
        depth[:2, :] = 0
        frames.append(SceneFrame(rgb, depth))
    return frames


def schedule(
    frames: Sequence[SceneFrame],
    *,
    fps: float = FPS,
    start_s: float = 1_700_000_000.0,
    rgb_lag: float = 0.25,
    pauses: Mapping[int, float] | None = None,
    missing_rgb: Collection[int] = (),
    calibration: DepthCalibration = TYPICAL_KINECT_V1,
) -> list[Entry]:
    """The index entries of ``frames`` as a Kinect would have sent them.

    Each frame's depth comes first, its colour ``rgb_lag`` of a period later (record
    time and device timestamp alike). ``pauses`` maps a frame index to extra seconds of
    silence before it (a sensor that stalls); ``missing_rgb`` lists frames whose colour
    image is left out (a frame lost on the USB bus).
    """
    pauses = pauses or {}
    period = 1.0 / fps
    entries: list[Entry] = []
    record_s = start_s
    paused_s = 0.0
    for i, frame in enumerate(frames):
        record_s += pauses.get(i, 0.0)
        paused_s += pauses.get(i, 0.0)
        ticks = TICKS_PER_FRAME * i + round(TICKS_PER_FRAME * paused_s * fps)
        raw = mm_to_raw(frame.depth_mm, calibration)
        entries.append(Entry("d", record_s, ticks, raw))
        if i not in missing_rgb:
            lag_ticks = round(TICKS_PER_FRAME * rgb_lag)
            entries.append(Entry("r", record_s + rgb_lag * period, ticks + lag_ticks, frame.rgb))
        record_s += period
    return entries


def write_recording(folder: str | Path, entries: Iterable[Entry]) -> Path:
    """Write a recording folder; ``INDEX.txt`` last, atomically, so a recording cut
    short is never half-listed. Returns the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for entry in entries:
        (folder / entry.name).write_bytes(_encode(entry))
        names.append(entry.name)
    with atomic_write(folder / "INDEX.txt", text=True) as stream:
        stream.write("".join(f"{name}\n" for name in names))
    return folder


def write_empty_recording(folder: str | Path) -> Path:
    """A recording with an empty index: fakenect opens it and plays nothing."""
    return write_recording(folder, [])


def _encode(entry: Entry) -> bytes:
    if entry.kind == "r":
        rgb = np.ascontiguousarray(entry.image, dtype=np.uint8)
        if rgb.shape != (HEIGHT, WIDTH, 3):
            raise ValueError(f"colour image must be {HEIGHT}x{WIDTH}x3, not {rgb.shape}")
        return f"P6 {WIDTH} {HEIGHT} 255\n".encode("ascii") + rgb.tobytes()
    if entry.kind == "d":
        raw = np.ascontiguousarray(entry.image, dtype="<u2")
        if raw.shape != (HEIGHT, WIDTH):
            raise ValueError(f"depth image must be {HEIGHT}x{WIDTH}, not {raw.shape}")
        return f"P5 {WIDTH} {HEIGHT} 65535\n".encode("ascii") + raw.tobytes()
    raise ValueError(f"entry kind must be 'r' or 'd', not {entry.kind!r}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m reachflow_freenect.fakenect_recording",
        description="Write a fakenect recording of a wall and a moving box.",
    )
    parser.add_argument("folder", type=Path, help="recording folder to write")
    parser.add_argument("--frames", type=int, default=30, help="frames (default 30, at most 41)")
    parser.add_argument("--wall-mm", type=int, default=1200, help="wall distance (mm)")
    parser.add_argument("--box-mm", type=int, default=800, help="box distance (mm)")
    args = parser.parse_args(argv)
    try:
        scene = box_scene(args.frames, wall_mm=args.wall_mm, box_mm=args.box_mm)
    except ValueError as exc:
        parser.error(str(exc))
    folder = write_recording(args.folder, schedule(scene))
    print(f"wrote {len(scene)} frames to {folder}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
