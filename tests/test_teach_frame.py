"""``reachflow teach frame`` end to end: a recording of rendered marker frames replayed as
the workcell's sensor, the command line, and a workcell whose comments must survive."""

from __future__ import annotations

import io
import struct
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from reachflow.calibration.aruco import detect_markers
from reachflow.calibration.rigid import RigidTransform, rotation_angle_deg
from reachflow.calibration.synthetic import PlacedMarker, looking_at, render_markers
from reachflow.cli import main
from reachflow.perception.frames import Frame
from reachflow.perception.projection import KINECT_V1
from reachflow.perception.recording import FrameRecorder

TRUTH = looking_at([-0.9, -0.6, 0.95], [0.05, 0.02, 0.0], 3.0)  # 1.5 m from the marker
MARKER = PlacedMarker(0, 0.15, RigidTransform.identity())

CELL = """\
# bench 3: the Kinect on the left pole
reachflow: 1
name: bench-3

sensor: {type: replay, frames: rec}   # what the Kinect saw
pose_model: {type: colour-marker}
localizer: {method: pinhole}
areas:
  N: {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}   # neutral
"""


def record(folder: Path, sensor: RigidTransform, markers=(MARKER,), count: int = 6) -> None:
    rng = np.random.default_rng(5)
    with FrameRecorder(folder, sensor_type="kinect", intrinsics=KINECT_V1) as recorder:
        for i in range(count):
            rgb = render_markers(sensor, KINECT_V1, list(markers), "4X4_50", rng,
                                 noise_grey=3.0, blur_px=0.8)
            recorder.write(Frame(i / 30.0, rgb, np.zeros(rgb.shape[:2], np.uint16), None, i))


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("marker") / "rec"
    record(folder, TRUTH)
    return folder


def workcell(tmp_path: Path, recording: Path, text: str = CELL) -> Path:
    path = tmp_path / "cell.yaml"
    path.write_text(text.replace("frames: rec", f"frames: {recording}"))
    return path


def written_pose(path: Path) -> RigidTransform:
    frame = yaml.safe_load(path.read_text())["frame"]
    return RigidTransform.from_position_rpy(frame["sensor_position"], frame["sensor_rpy_deg"])


def test_writes_the_frame_it_sees_keeping_the_file_and_a_second_run_changes_nothing(
    tmp_path: Path, recording: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = workcell(tmp_path, recording)
    before = path.read_text()
    assert main(["teach", "frame", str(path), "--frames", "6", "--yes"]) == 0
    out = capsys.readouterr().out
    assert "seen in 6 of 6 frames" in out and "wrote frame.sensor_position" in out
    after = path.read_text()
    assert after.startswith(before)  # every line kept; frame: added at the end
    pose = written_pose(path)
    # Rounded to the millimetre and a hundredth of a degree as written.
    assert np.linalg.norm(pose.translation - TRUTH.translation) < 0.005
    assert rotation_angle_deg(pose.rotation, TRUTH.rotation) < 0.5
    assert main(["teach", "frame", str(path), "--frames", "6", "--yes"]) == 0
    assert "already holds these values" in capsys.readouterr().out
    assert path.read_text() == after


def test_an_existing_frame_is_replaced_in_place(
    tmp_path: Path, recording: Path, capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    text = CELL.replace(
        "areas:",
        "frame:                     # taped on 2024-05-02\n"
        "  sensor_position: [-0.8, -0.5, 1.0]   # tape measure\n"
        "  sensor_rpy_deg: [0, 30, 30]\nareas:",
    )
    path = workcell(tmp_path, recording, text)
    before = path.read_text()
    monkeypatch.setattr("sys.stdin", io.StringIO("n\n"))
    assert main(["teach", "frame", str(path), "--frames", "4"]) == 0
    assert "not written" in capsys.readouterr().out
    assert path.read_text() == before
    assert main(["teach", "frame", str(path), "--frames", "4", "--yes"]) == 0
    out = capsys.readouterr().out
    assert "mm away)" in out and "° from the file's" in out
    lines = path.read_text().splitlines()
    assert lines[8].startswith("  sensor_position: [") and lines[8].endswith("]   # tape measure")
    assert lines[7] == "frame:                     # taped on 2024-05-02"
    assert len(lines) == len(text.splitlines())
    assert np.linalg.norm(written_pose(path).translation - TRUTH.translation) < 0.005


def test_the_marker_placed_in_the_workcell_by_marker_pose(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    marker_pose = RigidTransform.from_position_rpy((0.7, -0.1, 0.8), (0.0, 0.0, 90.0))
    truth = looking_at([-0.2, -0.3, 1.9], [0.7, -0.1, 0.8], -2.0)
    record(tmp_path / "rec", truth, [PlacedMarker(4, 0.15, marker_pose)], count=4)
    path = workcell(tmp_path, tmp_path / "rec")
    args = ["teach", "frame", str(path), "--frames", "4", "--id", "4", "--yes",
            "--marker-pose", "0.7", "-0.1", "0.8", "0", "0", "90"]
    assert main(args) == 0
    pose = written_pose(path)
    assert np.linalg.norm(pose.translation - truth.translation) < 0.005
    assert rotation_angle_deg(pose.rotation, truth.rotation) < 0.5


def test_no_marker_is_refused_in_one_line_and_the_file_is_untouched(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    record(tmp_path / "rec", TRUTH, markers=(), count=3)
    path = workcell(tmp_path, tmp_path / "rec")
    before = path.read_text()
    assert main(["teach", "frame", str(path), "--frames", "3", "--yes"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("reachflow: error: no 4X4_50 marker in 3 frames: put the whole marker")
    assert path.read_text() == before


def test_a_sensor_of_positions_is_refused(tmp_path: Path, capsys) -> None:
    path = tmp_path / "cell.yaml"
    path.write_text(CELL.replace("sensor: {type: replay, frames: rec}",
                                 "sensor: {type: simulated-operator}"))
    assert main(["teach", "frame", str(path)]) == 1
    err = capsys.readouterr().err
    assert "yields hand positions, not images" in err and err.count("\n") == 1


def test_a_bad_option_is_refused_before_anything_opens(tmp_path: Path, capsys) -> None:
    assert main(["teach", "frame", str(tmp_path / "none.yaml"), "--dictionary", "4X4_5O"]) == 2
    assert "did you mean" in capsys.readouterr().err
    assert main(["teach", "frame", str(tmp_path / "none.yaml"), "--id", "50"]) == 2
    assert "4X4_50 has ids 0 to 49" in capsys.readouterr().err


def png_chunks(data: bytes) -> dict[bytes, bytes]:
    chunks, at = {}, 8
    while at < len(data):
        (length,) = struct.unpack(">I", data[at:at + 4])
        chunks[data[at + 4:at + 8]] = data[at + 8:at + 8 + length]
        at += 12 + length
    return chunks


def test_a_printable_marker_is_written_at_true_size(tmp_path: Path, capsys) -> None:
    png = tmp_path / "marker.png"
    assert main(["teach", "frame", "any.yaml", "--write-marker", str(png), "--id", "7",
                 "--marker-size", "0.12"]) == 0
    assert "id 7, black square 120 mm" in capsys.readouterr().out
    chunks = png_chunks(png.read_bytes())
    per_metre, _, unit = struct.unpack(">IIB", chunks[b"pHYs"])
    assert unit == 1
    image = cv2.imread(str(png), cv2.IMREAD_GRAYSCALE)
    (sighting,) = [s for s in detect_markers(image) if s.id == 7]
    side_m = np.linalg.norm(sighting.corners[1] - sighting.corners[0]) / per_metre
    assert side_m == pytest.approx(0.12, abs=0.0005)
    pdf = tmp_path / "marker.pdf"
    assert main(["teach", "frame", "any.yaml", "--write-marker", str(pdf)]) == 0
    assert pdf.read_bytes().startswith(b"%PDF")
