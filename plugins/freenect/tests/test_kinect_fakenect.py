"""The kinect source end to end on fakenect: libfreenect's own replay library.

Each test writes a recording of a wall at 1.2 m and a box at 0.8 m that moves 12 px to
the right per frame, and reads it back through the plugin in a subprocess whose
``freenect`` binding loads fakenect. Frame ``i`` is recognisable in both images: its
wall colour is (i, 255 - i, 128) and its box starts at column 40 + 12 i.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from kinect_fakenect import Reading, read_fakenect
from reachflow_freenect.fakenect_recording import (
    box_scene,
    schedule,
    write_empty_recording,
    write_recording,
)

WALL_MM, BOX_MM = 1200, 800
BOX_ROWS = slice(190, 290)  # (480 - 100) // 2 = 190, box height 100


def frame_index_from_rgb(rgb: np.ndarray) -> int:
    return int(rgb[479, 639, 0])  # a wall pixel: red channel = frame index


def box_columns(mask_row: np.ndarray) -> tuple[int, int]:
    columns = np.flatnonzero(mask_row)
    return int(columns[0]), int(columns[-1]) + 1


def expected_box(index: int) -> tuple[int, int]:
    return 40 + 12 * index, 40 + 12 * index + 120


def assert_frames_match_recording(reading: Reading, indices: list[int]) -> None:
    scene = box_scene(max(indices) + 1, wall_mm=WALL_MM, box_mm=BOX_MM)
    for k, index in enumerate(indices):
        rgb, depth = reading.rgb[k], reading.depth_mm[k]
        assert np.array_equal(rgb, scene[index].rgb), f"frame {index}: colour differs"
        # Pairing: the depth frame is the colour frame's own (same box columns).
        assert box_columns(depth[240] < 1000) == expected_box(index), f"frame {index}"
        assert box_columns(np.all(rgb[240] == (0, 255, 0), axis=1)) == expected_box(index)
        # libfreenect's table steps by about 4.2 mm at 1.2 m and 1.9 mm at 0.8 m: the
        # nearest raw value plus truncation is within half a step plus 1 mm.
        wall = depth[2:][(depth[2:] >= 1000)]
        box = depth[BOX_ROWS][depth[BOX_ROWS] < 1000]
        assert np.abs(wall.astype(int) - WALL_MM).max() <= 3
        assert np.abs(box.astype(int) - BOX_MM).max() <= 2
        assert box.size == 100 * 120
        assert not depth[:2].any(), "rows recorded without reading must stay 0"


def test_frames_are_paired_copied_converted_and_on_the_run_clock(
    fakenect_env: dict[str, str], tmp_path: Path
) -> None:
    scene = box_scene(24, wall_mm=WALL_MM, box_mm=BOX_MM)
    recording = write_recording(tmp_path / "rec", schedule(scene, missing_rgb={9}))
    reading = read_fakenect(
        fakenect_env,
        recording,
        tmp_path / "out",
        seconds=6.0,
        max_frames=22,
        options={"tilt_deg": 10, "led": "red"},  # fakenect accepts and ignores both
    )
    assert "error" not in reading.report
    indices = [frame_index_from_rgb(rgb) for rgb in reading.rgb]
    # Frame 9 lost its colour image: its depth must not be paired with frame 10's.
    assert 9 not in indices
    assert indices == sorted(indices)
    # Only the first frames may go while the pairer learns the frame period.
    assert set(range(2, 24)) - {9} <= set(indices)
    assert_frames_match_recording(reading, indices)

    assert reading.report["dtypes"] == [["uint8", "uint16"]] * len(indices)
    assert reading.report["shapes"] == [[[480, 640, 3], [480, 640]]] * len(indices)
    assert reading.report["intrinsics"] == [[525.0, 525.0, 319.5, 239.5, 640, 480]] * len(indices)
    # t is the run's clock when the pair arrived: inside the run, 30 Hz apart.
    assert reading.report["clock_at_open"] <= reading.t[0]
    assert reading.t[-1] <= reading.report["clock_after_last"]
    # fakenect paces frames by their record times (1/30 s apart) and is never early; a
    # busy machine only makes it late.
    elapsed = reading.t - reading.t[0]
    recorded = (np.array(indices) - indices[0]) / 30.0
    assert np.all(np.diff(reading.t) > 0)
    assert np.all(elapsed >= recorded - 0.01)
    assert float(np.median(np.diff(reading.t))) < 0.1
    assert list(np.diff(reading.seq)) == [1] * (len(indices) - 1)
    figures = reading.report["figures"]
    assert figures["frames_delivered"] == len(indices)
    assert figures["driver"] == "fakenect"
    assert figures["frames_unpaired"] >= 1  # frame 9's depth
    assert reading.sensor_events() == []
    assert [e for e in reading.events if e["type"] == "warning"] == []


def test_a_stalled_sensor_is_reported_lost_then_recovered(
    fakenect_env: dict[str, str], tmp_path: Path
) -> None:
    scene = box_scene(16, wall_mm=WALL_MM, box_mm=BOX_MM)
    recording = write_recording(tmp_path / "rec", schedule(scene, pauses={8: 1.2}))
    # Frames 1..15 when frame 1 pairs (it does, see the first test); else the recording
    # ends first, which only adds a third sensor event after these two.
    reading = read_fakenect(fakenect_env, recording, tmp_path / "out", seconds=6.0, max_frames=15)
    indices = [frame_index_from_rgb(rgb) for rgb in reading.rgb]
    assert set(range(2, 16)) <= set(indices)
    assert_frames_match_recording(reading, indices)

    lost, recovered = reading.sensor_events()[:2]
    assert lost["status"] == "lost"
    assert recovered["status"] == "recovered"
    for words in ("Kinect device 0", "lsusb | grep 045e", "plugdev", "power supply"):
        assert words in lost["message"]
    before = reading.t[indices.index(7)]
    after = reading.t[indices.index(8)]
    assert after - before > 1.1  # the 1.2 s silence of the recording
    assert before + 0.5 <= lost["t"] < after  # lost after 0.5 s without a frame
    assert after <= recovered["t"] <= after + 0.5  # recovered with the first new frame
    figures = reading.report["figures"]
    assert figures["read_failures"] >= 1
    assert figures["reconnects"] == 0  # a stall shorter than 2 s keeps the device open


def test_an_empty_recording_is_a_lost_sensor_not_a_crash(
    fakenect_env: dict[str, str], tmp_path: Path
) -> None:
    recording = write_empty_recording(tmp_path / "empty")
    reading = read_fakenect(fakenect_env, recording, tmp_path / "out", seconds=1.5)
    assert "error" not in reading.report
    assert reading.rgb.shape[0] == 0
    events = reading.sensor_events()
    assert [e["status"] for e in events] == ["lost"]  # once, not once per retry
    assert "event loop ended" in events[0]["message"]
    assert "Kinect device 0" in events[0]["message"]
    # frames() kept retrying until the run stopped it, 1.5 s in.
    assert reading.report["clock_after_last"] >= 1.4
    figures = reading.report["figures"]
    assert figures["frames_delivered"] == 0
    assert figures["reconnects"] >= 2  # retried after 0.25 s and 0.5 s more
    assert figures["read_failures"] >= 3


@pytest.mark.parametrize("folder", ["missing", "no-index"])
def test_a_recording_without_index_fails_at_open_in_one_line(
    fakenect_env: dict[str, str], tmp_path: Path, folder: str
) -> None:
    # fakenect itself would exit(1) the whole process on its first read.
    recording = tmp_path / folder
    if folder == "no-index":
        recording.mkdir()
    reading = read_fakenect(fakenect_env, recording, tmp_path / "out", seconds=1.0)
    error = reading.report["error"]
    assert "\n" not in error
    assert f"FAKENECT_PATH={recording} has no INDEX.txt" in error
