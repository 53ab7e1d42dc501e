"""The RGB-D recording format: FrameRecorder → folder → read_recording / ``replay frames:``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from replay_rgbd_support import H, W, make_source, replay

from reachflow.components import ComponentError
from reachflow.perception.frames import Frame
from reachflow.perception.projection import KINECT_V1, PinholeIntrinsics
from reachflow.perception.recording import (
    FORMAT_NAME,
    FORMAT_VERSION,
    FrameRecorder,
    RecordingError,
    read_recording,
)


def noisy_frame(i: int, t: float | None = None, seq: int | None = None, **kw: Any) -> Frame:
    """Random colour and depth over the full ranges: PNG must keep every value exactly."""
    rng = np.random.default_rng(i)
    rgb = rng.integers(0, 256, size=(H, W, 3), dtype=np.uint8)
    depth = rng.integers(0, 65536, size=(H, W), dtype=np.uint16)
    depth[0, :4] = (0, 1, 65534, 65535)
    return Frame(t if t is not None else 10.0 + i / 30, rgb, depth, seq=seq if seq else i, **kw)


def record(folder: Path, frames: list[Frame], **options: Any) -> Path:
    options.setdefault("sensor_type", "kinect")
    with FrameRecorder(folder, **options) as recorder:
        for frame in frames:
            recorder.write(frame)
    return folder


def recording_error(folder: Path) -> str:
    with pytest.raises(RecordingError) as info:
        _, stream = read_recording(folder)
        list(stream)
    return str(info.value)


# --------------------------------------------------------------------------- round trip


def test_replay_gives_back_exactly_what_was_recorded(tmp_path: Path) -> None:
    written = [noisy_frame(i, seq=2 * i + 5) for i in range(5)]  # the sensor skipped every other
    record(tmp_path / "rec", written, intrinsics=KINECT_V1)
    frames, source, _ = replay(tmp_path, frames="rec")
    assert len(frames) == 5
    for got, want in zip(frames, written, strict=True):
        assert np.array_equal(got.rgb, want.rgb)  # RGB stays RGB through cv2's BGR files
        assert np.array_equal(got.depth_mm, want.depth_mm)
        assert got.rgb.dtype == np.uint8 and got.depth_mm.dtype == np.uint16
        assert (got.t, got.seq, got.intrinsics) == (want.t, want.seq, KINECT_V1)
    assert source.figures() == {"frames_replayed": 5}


def test_colour_files_are_ordinary_png_in_rgb(tmp_path: Path) -> None:
    # A pure red frame must open as red in any image viewer: the BGR swap is handled.
    frame = noisy_frame(0)
    frame.rgb[...] = (255, 0, 0)
    record(tmp_path / "rec", [frame])
    bgr = cv2.imread(str(tmp_path / "rec" / "000000-color.png"), cv2.IMREAD_UNCHANGED)
    assert tuple(bgr[0, 0]) == (0, 0, 255)
    depth = cv2.imread(str(tmp_path / "rec" / "000000-depth.png"), cv2.IMREAD_UNCHANGED)
    assert depth.dtype == np.uint16 and depth[0, 3] == 65535


def test_the_index_describes_the_recording(tmp_path: Path) -> None:
    k = PinholeIntrinsics(500.0, 501.0, 15.5, 11.5, W, H)
    record(tmp_path / "rec", [noisy_frame(0, intrinsics=k), noisy_frame(1)], sensor_type="ros")
    index = json.loads((tmp_path / "rec" / "recording.json").read_text())
    assert index["format"] == FORMAT_NAME and index["version"] == FORMAT_VERSION
    assert (index["frames"], index["complete"], index["sensor_type"]) == (2, True, "ros")
    assert index["size"] == [W, H]
    # No intrinsics given: the first frame's are kept.
    assert index["intrinsics"] == {
        "fx": 500.0,
        "fy": 501.0,
        "cx": 15.5,
        "cy": 11.5,
        "width": W,
        "height": H,
    }
    assert index["created"].endswith("Z")
    times = (tmp_path / "rec" / "frames.csv").read_text().splitlines()
    assert times[0] == "index,seq,t"
    assert times[1:] == [f"0,0,{10.0!r}", f"1,1,{10.0 + 1 / 30!r}"]
    info, _ = read_recording(tmp_path / "rec")
    assert (info.frames, info.size, info.first_t, info.last_t) == (2, (W, H), 10.0, 10.0 + 1 / 30)


def test_clock_and_window_use_the_recorded_times(tmp_path: Path) -> None:
    record(tmp_path / "rec", [noisy_frame(i, t=5.0 + i) for i in range(6)])  # t = 5 .. 10
    source, _ = make_source(tmp_path, frames="rec")
    assert source.make_clock().now() == 5.0  # before open(), from the index
    frames, _, _ = replay(tmp_path, frames="rec", start_s=6.5, end_s=9.0)
    assert [f.t for f in frames] == [7.0, 8.0, 9.0]
    source, _ = make_source(tmp_path, frames="rec", start_s=6.5)
    assert source.make_clock().now() == 6.5


def test_a_window_outside_the_recording_is_an_error(tmp_path: Path) -> None:
    record(tmp_path / "rec", [noisy_frame(i, t=float(i)) for i in range(3)])
    source, _ = make_source(tmp_path, frames="rec", start_s=10)
    with pytest.raises(ComponentError, match=r"no frames between start_s=10 \(its frames span"):
        source.open()


def test_an_empty_recording_has_nothing_to_replay(tmp_path: Path) -> None:
    record(tmp_path / "rec", [])
    info, stream = read_recording(tmp_path / "rec")
    assert (info.frames, info.size, list(stream)) == (0, None, [])
    source, _ = make_source(tmp_path, frames="rec")
    with pytest.raises(ComponentError, match="has no frames; nothing to replay"):
        source.open()


# --------------------------------------------------------------------------- crashes


def test_a_crash_loses_at_most_the_frames_since_the_last_commit(tmp_path: Path) -> None:
    recorder = FrameRecorder(tmp_path / "rec", sensor_type="kinect", commit_every=10)
    for i in range(25):
        recorder.write(noisy_frame(i))
    # The process dies here: frames 20..24 were written but never committed, and the
    # last row is half-written.
    with open(tmp_path / "rec" / "frames.csv", "a", encoding="utf-8") as stream:
        stream.write("25,25,10.8")
    info, stream = read_recording(tmp_path / "rec")
    assert (info.frames, info.complete) == (20, False)
    frames = list(stream)
    assert [f.seq for f in frames] == list(range(20))
    assert np.array_equal(frames[19].rgb, noisy_frame(19).rgb)
    recorder.close()
    assert read_recording(tmp_path / "rec")[0].frames == 25


def test_a_recording_is_never_overwritten(tmp_path: Path) -> None:
    record(tmp_path / "rec", [noisy_frame(0)])
    with pytest.raises(RecordingError, match=r"rec is not empty; record into a new or empty"):
        FrameRecorder(tmp_path / "rec", sensor_type="kinect")
    (tmp_path / "file").write_text("x")
    with pytest.raises(RecordingError, match="is a file"):
        FrameRecorder(tmp_path / "file", sensor_type="kinect")
    (tmp_path / "empty").mkdir()
    record(tmp_path / "empty", [noisy_frame(0)])  # an empty folder is fine
    assert read_recording(tmp_path / "empty")[0].frames == 1


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda f: Frame(f.t, f.rgb[:, :, 0], f.depth_mm), "colour is uint8 (24, 32); expected"),
        (lambda f: Frame(f.t, f.rgb, f.depth_mm.astype(np.float32)), "depth is float32"),
        (lambda f: Frame(f.t, f.rgb[:12, :16], f.depth_mm[:12, :16]), "frame 1 is 16x12; this"),
        (lambda f: Frame(9.0, f.rgb, f.depth_mm), "t=9.0 is not a finite time at or after"),
        (lambda f: Frame(float("nan"), f.rgb, f.depth_mm), "t=nan is not a finite time"),
    ],
)
def test_frames_that_do_not_fit_the_recording_are_refused(
    tmp_path: Path, change: Any, message: str
) -> None:
    with FrameRecorder(tmp_path / "rec", sensor_type="kinect") as recorder:
        recorder.write(noisy_frame(0))  # 32x24 at t=10
        with pytest.raises(RecordingError, match=message.replace("(", r"\(").replace(")", r"\)")):
            recorder.write(change(noisy_frame(1)))
    assert read_recording(tmp_path / "rec")[0].frames == 1


def test_writing_after_close_is_an_error(tmp_path: Path) -> None:
    recorder = FrameRecorder(tmp_path / "rec", sensor_type="kinect")
    recorder.close()
    recorder.close()  # closing twice is harmless
    with pytest.raises(RecordingError, match="closed"):
        recorder.write(noisy_frame(0))


# --------------------------------------------------------------------------- hostile input


@pytest.fixture
def rec(tmp_path: Path) -> Path:
    return record(tmp_path / "rec", [noisy_frame(i) for i in range(3)])


def edit_index(rec: Path, **changes: Any) -> None:
    path = rec / "recording.json"
    index = json.loads(path.read_text())
    index.update(changes)
    path.write_text(json.dumps(index))


def test_missing_folder(tmp_path: Path) -> None:
    assert recording_error(tmp_path / "nowhere").startswith(
        f"recording folder {tmp_path / 'nowhere'} does not exist"
    )


def test_a_folder_without_an_index_is_not_a_recording(tmp_path: Path) -> None:
    (tmp_path / "rec").mkdir()
    message = recording_error(tmp_path / "rec")
    assert message == (
        f"{tmp_path / 'rec'} has no recording.json: not a reachflow recording "
        "(make one with `reachflow record`)"
    )


def test_a_file_instead_of_a_folder_hints_at_bags(tmp_path: Path) -> None:
    (tmp_path / "s.bag").write_bytes(b"#ROSBAG V2.0\n")
    assert "(ROS bags go under bag:, not frames:)" in recording_error(tmp_path / "s.bag")


def test_an_index_that_is_not_json(rec: Path) -> None:
    (rec / "recording.json").write_text('{"format": "reachflow-rgbd",\n "frames": }')
    assert recording_error(rec).startswith(f"{rec / 'recording.json'}:2: not valid JSON")


def test_another_format(rec: Path) -> None:
    edit_index(rec, format="rosbag")
    assert "format is 'rosbag'; expected 'reachflow-rgbd'" in recording_error(rec)


def test_a_newer_version_asks_for_an_upgrade(rec: Path) -> None:
    edit_index(rec, version=FORMAT_VERSION + 1)
    message = recording_error(rec)
    assert f"version {FORMAT_VERSION + 1} was written by a newer reachflow" in message
    assert "upgrade reachflow" in message


@pytest.mark.parametrize("version", [0, "1", None, True])
def test_an_unknown_version(rec: Path, version: Any) -> None:
    edit_index(rec, version=version)
    assert "version" in recording_error(rec)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"frames": -1}, "frames is -1; expected a count >= 0"),
        ({"size": [32]}, "size is [32]; expected [width, height]"),
        ({"intrinsics": {"fx": 1}}, "intrinsics is {'fx': 1}; expected null or numbers"),
    ],
)
def test_bad_index_fields(rec: Path, changes: dict, message: str) -> None:
    edit_index(rec, **changes)
    assert message in recording_error(rec)


def test_an_index_promising_more_frames_than_the_times(rec: Path) -> None:
    edit_index(rec, frames=5)
    assert "frames.csv has 3 frames but recording.json says 5: the recording is damaged" in (
        recording_error(rec)
    )


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        (["index,seq,t", "0,0,1.0", "2,1,2.0", "3,2,3.0"], "frames.csv:3: index 2; expected 1"),
        (["index,seq,t", "0,0,1.0", "1,1,0.5", "2,2,3.0"], "frames.csv:3: t=0.5 is earlier"),
        (["index,seq,t", "0,0,1.0", "1,1", "2,2,3.0"], "frames.csv:3: 2 columns; expected 3"),
        (["index,seq,t", "0,0,1.0", "1,x,2", "2,2,3.0"], "frames.csv:3: '1,x,2' is not"),
        (["index,seq,t", "0,0,1.0", "1,1,inf", "2,2,3.0"], "frames.csv:3: t=inf is not finite"),
        (["seq,t", "0,1.0"], "frames.csv:1: header is 'seq,t'; expected 'index,seq,t'"),
    ],
)
def test_damaged_times(rec: Path, lines: list[str], message: str) -> None:
    (rec / "frames.csv").write_text("\n".join(lines) + "\n")
    assert message.replace("not finite", "not a finite number") in recording_error(rec)


def test_missing_times(rec: Path) -> None:
    (rec / "frames.csv").unlink()
    assert recording_error(rec) == f"{rec / 'frames.csv'} is missing: the recording is damaged"


def test_a_missing_image_is_named_before_any_frame_is_read(rec: Path) -> None:
    (rec / "000002-depth.png").unlink()
    with pytest.raises(RecordingError, match=r"000002-depth\.png is missing: the recording is"):
        read_recording(rec)  # not only when frame 2 is reached


def test_a_corrupt_image_is_named(rec: Path) -> None:
    (rec / "000001-color.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 40)
    _, stream = read_recording(rec)
    assert next(stream).seq == 0
    with pytest.raises(RecordingError) as info:
        next(stream)
    assert str(info.value) == (
        f"{rec / '000001-color.png'} cannot be decoded as PNG: the recording is damaged"
    )


@pytest.mark.parametrize(
    ("name", "image", "message"),
    [
        ("000000-color.png", np.zeros((H, W), np.uint16), "16-bit with 1 channel; expected an 8"),
        ("000000-depth.png", np.zeros((H, W, 3), np.uint8), "8-bit with 3 channels; expected a 16"),
        ("000000-depth.png", np.zeros((12, 16), np.uint16), "is 16x12; recording.json says 32x24"),
    ],
)
def test_an_image_of_the_wrong_kind_is_named(
    rec: Path, name: str, image: np.ndarray, message: str
) -> None:
    cv2.imwrite(str(rec / name), image)
    assert message in recording_error(rec)
    assert name in recording_error(rec)


def test_replay_reports_recording_errors_at_open(rec: Path) -> None:
    (rec / "000001-color.png").unlink()
    source, _ = make_source(rec.parent, frames="rec")
    with pytest.raises(ComponentError, match=r"000001-color\.png is missing"):
        source.open()
