"""The ``openpose`` component: registration, options, open(), detect() and its pixels."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from openpose_testing import draw_maps, make_model, person_at
from reachflow_openpose import OpenPoseModel
from reachflow_openpose.decode import Peak, Person
from reachflow_openpose.geometry import InputGeometry
from reachflow_openpose.inference import BodyPoseEstimator
from reachflow_openpose.weights import save_random_weights
from torch import nn

from reachflow.components import ComponentError
from reachflow.host import load_host
from reachflow.perception.frames import Frame, Keypoint
from reachflow.testing import write_bench_workcell
from reachflow.workcell import validate_file


def frame(width: int = 640, height: int = 480, t: float = 0.0) -> Frame:
    return Frame(
        t,
        np.zeros((height, width, 3), dtype=np.uint8),
        np.zeros((height, width), dtype=np.uint16),
    )


def test_installed_plugin_provides_the_openpose_type() -> None:
    host = load_host(autoload=True)
    assert host.component_type("pose_model", "openpose") is OpenPoseModel
    provider = host.provider("pose_model", "openpose")
    assert provider is not None
    assert provider.distribution == "reachflow-openpose"


def test_importing_the_plugin_does_not_import_torch() -> None:
    code = (
        "import sys, reachflow_openpose; (cls,) = reachflow_openpose.reachflow_component_types(); "
        "cls.options_schema; print('torch' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True, timeout=60)
    assert result.stdout.strip() == "False"


def validate(tmp_path: Path, pose_model: str) -> list[str]:
    path = write_bench_workcell(tmp_path)
    path.write_text(path.read_text() + f"pose_model: {pose_model}\n")
    return [d.format() for d in validate_file(path, load_host(autoload=True))]


def test_a_misspelt_keypoint_gets_did_you_mean_with_its_line(tmp_path: Path) -> None:
    messages = validate(tmp_path, "{type: openpose, weights: w.pth, keypoint: right_wirst}")
    (error,) = [m for m in messages if "keypoint" in m]
    assert "pose_model.keypoint" in error
    assert "did you mean 'right_wrist'" in error
    assert error.startswith(f"{tmp_path / 'bench.yaml'}:")


def test_weights_are_required_and_unknown_options_refused(tmp_path: Path) -> None:
    messages = validate(tmp_path, "{type: openpose, stage: 3}")
    assert any("missing required key 'weights': a non-empty string (path of the body "
               "network's weights" in m for m in messages), messages
    assert any("'stage'" in m and "did you mean 'stages'" in m for m in messages), messages


def test_a_valid_block_has_no_errors(tmp_path: Path) -> None:
    block = ("{type: openpose, weights: w.pth, keypoint: left_wrist, input_height: 256, "
             "stages: 3, min_confidence: 0.3, threads: 1}")
    (only,) = validate(tmp_path, block)
    # The bench's sensor yields positions, so the core only warns that the block is unused.
    assert "pose_model: warning: is not used" in only


def test_open_with_a_missing_file_names_it_and_how_paths_resolve(tmp_path: Path) -> None:
    model = make_model(tmp_path, weights="models/body.pth")
    with pytest.raises(ComponentError) as caught:
        model.open()
    message = str(caught.value)
    assert str(tmp_path / "models" / "body.pth") in message
    assert "resolve against the workcell file's folder" in message
    model.close()  # safe after a failed open


@pytest.fixture(scope="module")
def two_stage_weights(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return save_random_weights(tmp_path_factory.mktemp("w") / "weights.pth", stages=2)


def test_open_loads_weights_relative_to_the_workcell_and_sets_threads(
    two_stage_weights: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = torch.get_num_threads()
    model = make_model(two_stage_weights.parent, stages=2, threads=1, input_height=184)
    try:
        model.open()
        assert torch.get_num_threads() == 1
        assert model.estimator is not None and model.estimator.input_height == 184
        started = time.perf_counter()
        found = model.detect(frame())
        elapsed = time.perf_counter() - started
        assert found is None or isinstance(found, Keypoint)  # random weights: anything
        with capsys.disabled():
            print(f"\n[openpose] detect() 640x480 at 184 rows, 2 stages, 1 thread: "
                  f"{elapsed * 1000:.0f} ms")
    finally:
        model.close()
        torch.set_num_threads(before)


def test_the_stages_option_must_match_the_weights(two_stage_weights: Path) -> None:
    model = make_model(two_stage_weights.parent, stages=6)
    with pytest.raises(ComponentError, match="set the pose_model option 'stages: 2'"):
        model.open()


class FixedPeople:
    """Stands in for the estimator: returns the same people for every frame."""

    def __init__(self, people: list[Person]) -> None:
        self.people_found = people

    def people(self, rgb: np.ndarray) -> list[Person]:
        return self.people_found


def person(score: float, **parts: Peak) -> Person:
    from reachflow_openpose.decode import PART_INDEX

    slots: list[Peak | None] = [None] * 18
    for name, peak in parts.items():
        slots[PART_INDEX[name]] = peak
    return Person(tuple(slots), score)


def test_detect_reports_the_tracked_persons_keypoint_and_nobody_elses(tmp_path: Path) -> None:
    tracked = person(9.0, neck=Peak(100, 50, 0.9), right_wrist=Peak(80.5, 120.25, 0.6))
    other = person(4.0, neck=Peak(400, 50, 0.9), right_wrist=Peak(420, 120, 0.9),
                   left_wrist=Peak(380, 120, 0.8))
    model = make_model(tmp_path)
    model.estimator = FixedPeople([other, tracked])  # type: ignore[assignment]
    assert model.detect(frame()) == Keypoint(80.5, 120.25, 0.6)
    # The tracked person has no left wrist: the other one's is not borrowed.
    left = make_model(tmp_path, keypoint="left_wrist")
    left.estimator = FixedPeople([other, tracked])  # type: ignore[assignment]
    assert left.detect(frame()) is None
    strict = make_model(tmp_path, min_confidence=0.7)
    strict.estimator = FixedPeople([tracked, other])  # type: ignore[assignment]
    assert strict.detect(frame()) is None  # 0.6 < 0.7
    nobody = make_model(tmp_path)
    nobody.estimator = FixedPeople([])  # type: ignore[assignment]
    assert nobody.detect(frame()) is None


def test_detect_keeps_pixels_inside_the_frame_and_confidence_in_0_1(tmp_path: Path) -> None:
    edge = person(5.0, right_wrist=Peak(-0.4, 480.2, 1.3))
    model = make_model(tmp_path)
    model.estimator = FixedPeople([edge])  # type: ignore[assignment]
    assert model.detect(frame()) == Keypoint(0.0, 479.0, 1.0)


def test_detect_refuses_frames_that_are_not_rgb_and_needs_open(tmp_path: Path) -> None:
    model = make_model(tmp_path)
    with pytest.raises(RuntimeError, match="before open"):
        model.detect(frame())
    model.estimator = BodyPoseEstimator(nn.Identity())
    grey = Frame(0.0, np.zeros((48, 64), dtype=np.uint8), np.zeros((48, 64), dtype=np.uint16))
    with pytest.raises(ComponentError, match=r"openpose cannot use this frame: .*\(H, W, 3\)"):
        model.detect(grey)


class DrawnNetwork(nn.Module):
    """Outputs the maps of people drawn at chosen cells of the output grid."""

    def __init__(self, heat: np.ndarray, pafs: np.ndarray) -> None:
        super().__init__()
        self.heat = torch.from_numpy(heat)[None]
        self.pafs = torch.from_numpy(pafs)[None]

    def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        assert tuple(image.shape[2:]) == (self.heat.shape[2] * 8, self.heat.shape[3] * 8)
        return self.pafs, self.heat


def test_a_person_drawn_in_network_cells_is_reported_in_frame_pixels(tmp_path: Path) -> None:
    # A 640 x 480 frame at 368 rows: output cell (i, j) is centred on resized pixel
    # (8 i + 3.5, 8 j + 3.5), i.e. frame pixel ((8 i + 4) / (491/640) - 0.5,
    # (8 j + 4) / (368/480) - 0.5). Draw a person whose right wrist is at cell
    # (41.0, 30.0) and the model must report about (433.2, 318.3): within a pixel or
    # two of frame pixels (the maps are coarse: one cell is 10.4 frame pixels).
    geometry = InputGeometry.for_frame(640, 480, 368)
    width, height = geometry.output_size
    scale = 0.1  # the template is in frame-sized pixels; a cell is ~10 of them
    cells = {name: (20 + dx * scale, 15 + dy * scale)
             for name, (dx, dy) in person_at(0, 0).items()}
    cells["right_wrist"] = (41.0, 30.0)
    cells["right_elbow"] = (33.0, 24.0)
    heat, pafs = draw_maps([cells], width, height, sigma=1.0, limb_width=1.0)
    model = make_model(tmp_path)
    model.estimator = BodyPoseEstimator(DrawnNetwork(heat, pafs), input_height=368)
    found = model.detect(frame())
    assert found is not None
    expected = ((8 * 41 + 4) / (491 / 640) - 0.5, (8 * 30 + 4) / (368 / 480) - 0.5)
    assert (found.u, found.v) == pytest.approx(expected, abs=2.0)
    assert found.confidence == pytest.approx(1.0, abs=0.1)
    assert model.last_people and model.last_people[0].part("right_wrist") is not None
