"""The plugin as installed: registration, cheap import, options and their errors."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from mediapipe_testing import make_model
from reachflow_mediapipe import BLAZEPOSE_LANDMARKS, MediapipePose

from reachflow.components import ComponentError
from reachflow.host import load_host
from reachflow.testing import write_bench_workcell
from reachflow.workcell import validate_file


def test_installed_plugin_provides_the_mediapipe_pose_type() -> None:
    host = load_host(autoload=True)
    assert host.component_type("pose_model", "mediapipe-pose") is MediapipePose
    provider = host.provider("pose_model", "mediapipe-pose")
    assert provider is not None
    assert provider.distribution == "reachflow-mediapipe"


def test_loading_the_plugin_does_not_import_mediapipe() -> None:
    code = (
        "import sys, reachflow_mediapipe as plugin; "
        "types = plugin.reachflow_component_types(); "
        "assert [t.type_name for t in types] == ['mediapipe-pose']; "
        "heavy = [m for m in ('mediapipe', 'cv2', 'google.protobuf', 'skimage') "
        "if m in sys.modules]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_keypoint_names_are_the_landmarks_mediapipe_gives_those_names() -> None:
    from mediapipe.python.solutions.pose import PoseLandmark

    for name, index in BLAZEPOSE_LANDMARKS.items():
        assert PoseLandmark[name.upper()] == index, name


def bench_with_pose_model(folder: Path, block: str) -> Path:
    path = write_bench_workcell(folder)
    with path.open("a") as f:
        f.write(f"pose_model: {block}\n")
    return path


def test_a_misspelt_keypoint_is_located_and_gets_a_did_you_mean(tmp_path: Path) -> None:
    path = bench_with_pose_model(tmp_path, "{type: mediapipe-pose, keypoint: rigth_wrist}")
    line = len(path.read_text().splitlines())
    errors = [d for d in validate_file(path, load_host()) if d.is_error]
    assert len(errors) == 1
    assert (errors[0].line, errors[0].key_path) == (line, "pose_model.keypoint")
    assert "did you mean 'right_wrist'?" in errors[0].message


def test_the_models_that_would_be_downloaded_are_refused_with_the_reason(
    tmp_path: Path,
) -> None:
    path = bench_with_pose_model(tmp_path, "{type: mediapipe-pose, model_complexity: 2}")
    errors = [d for d in validate_file(path, load_host()) if d.is_error]
    assert [e.key_path for e in errors] == ["pose_model.model_complexity"]
    assert "downloaded" in errors[0].message


def test_thresholds_outside_zero_to_one_are_located(tmp_path: Path) -> None:
    path = bench_with_pose_model(
        tmp_path, "{type: mediapipe-pose, min_confidence: 1.5, min_tracking_confidence: -0.1}"
    )
    errors = [d for d in validate_file(path, load_host()) if d.is_error]
    assert sorted(e.key_path for e in errors) == [
        "pose_model.min_confidence",
        "pose_model.min_tracking_confidence",
    ]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"keypoint": "rigth_wrist"}, "did you mean 'right_wrist'?"),
        ({"keypoint": "neck"}, "expected one of 'nose',"),
        ({"min_confidense": 0.4}, "did you mean 'min_confidence'?"),
        ({"min_confidence": 2}, "expected a number >= 0 and <= 1"),
        ({"min_detection_confidence": True}, "expected a number >= 0 and <= 1"),
        ({"model_complexity": 0}, "which reachflow never does"),
    ],
)
def test_a_model_built_in_code_checks_its_options(options: dict, message: str) -> None:
    with pytest.raises(ComponentError, match=re.escape(message)):
        make_model(**options)


def test_open_without_mediapipe_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("mediapipe", "mediapipe.python", "mediapipe.python.solutions"):
        monkeypatch.setitem(sys.modules, name, None)  # None in sys.modules: ImportError
    model = make_model()
    with pytest.raises(ComponentError, match=re.escape("pip install --no-deps mediapipe==0.10.14")):
        model.open()
    model.close()
