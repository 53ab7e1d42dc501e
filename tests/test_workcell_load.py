"""Building the Workcell dataclass from a valid file: defaults, conversions, paths."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest
from test_workcell_fakes import DATA, MINIMAL, make_host, write

from reachflow.geometry import Area
from reachflow.host import load_host
from reachflow.workcell import check_workcell, load_workcell, validate_file
from reachflow.workcell.model import (
    ComponentConfig,
    PredictionConfig,
    TrackingConfig,
    Workcell,
)


def test_minimal_workcell_loads_to_the_expected_dataclass() -> None:
    path = DATA / "minimal.yaml"
    workcell = load_workcell(path, make_host())
    assert workcell == Workcell(
        path=path.absolute(),
        name="minimal",  # no name: the file name without its extension
        sensor=ComponentConfig("replay", {"positions": "session.csv"}, "sensor"),
        areas={"N": Area("N", (0.30, 0.00, 0.80), 0.08, 0.10, critical=False)},
        tracking=TrackingConfig(),
        prediction=PredictionConfig(),
        data={
            "reachflow": 1,
            "sensor": {"type": "replay", "positions": "session.csv"},
            "areas": {"N": {"center": [0.30, 0.00, 0.80], "radius": 0.08, "height": 0.10}},
        },
    )
    assert workcell.predicts_only
    assert workcell.resume_after_s == 1.0


def test_full_bench_loads_every_section() -> None:
    workcell = load_workcell(DATA / "qc-bench.yaml", make_host())
    assert workcell.name == "qc-bench"
    # Areas in file order; the merge key supplied radius/height, QC1_out overrides radius.
    assert list(workcell.areas) == ["N", "QC1_in", "QC1_out"]
    assert workcell.areas["QC1_in"] == Area("QC1_in", (0.70, -0.35, 0.80), 0.08, 0.10, True)
    assert workcell.areas["QC1_out"].radius == 0.06
    assert workcell.critical_areas == ["QC1_in", "QC1_out"]
    assert workcell.tracking == TrackingConfig(ttl_s=1.5, max_motion_s=3.0, min_distance_m=0.08)
    assert workcell.robot == ComponentConfig("fake-arm", {"speed": 0.6}, "robot")
    # Integers become floats; lists become tuples.
    assert workcell.joint_states["qc1_out"] == (-0.9, -1.2, 1.8, -2.1, -1.571, 0.0)
    assert all(isinstance(a, float) for a in workcell.joint_states["qc1_out"])
    assert workcell.motions == {
        "home_to_qc1": ("home", "qc1_in"),
        "qc1_to_out": ("qc1_in", "qc1_out", "home"),
    }
    assert workcell.critical_map == {"qc1_in": "QC1_in", "qc1_out": "QC1_out", "home": None}
    # resume_after_s is the core's: on the Workcell, not in the task's options.
    assert workcell.resume_after_s == 2.5
    assert workcell.task == ComponentConfig(
        "cycle", {"motions": ["home_to_qc1", "qc1_to_out"]}, "task"
    )
    assert workcell.outputs == (
        ComponentConfig("event-log", {"path": "run.jsonl"}, "outputs[0]"),
        ComponentConfig("event-log", {"path": "hands.jsonl", "hands": True}, "outputs[1]"),
    )
    assert workcell.frame == {"sensor_position": [0.0, 0.0, 1.0], "sensor_rpy_deg": [0.0, 6.0, 0.0]}
    # The raw data keeps everything (the task's resume_after_s too) and is JSON-compatible.
    assert workcell.data["task"]["resume_after_s"] == 2.5
    assert json.loads(json.dumps(workcell.data)) == workcell.data


def test_relative_library_path_resolves_against_the_files_folder(tmp_path) -> None:
    folder = tmp_path / "bench"
    folder.mkdir()
    path = write(folder, MINIMAL + "prediction: {library: motions/lib.npz, learn: frozen}\n")
    workcell = load_workcell(path, make_host())
    assert workcell.prediction.library == folder / "motions" / "lib.npz"
    assert workcell.prediction.learn == "frozen"
    assert workcell.resolve("session.csv") == folder / "session.csv"


def test_a_relative_file_argument_still_resolves_against_the_files_folder(
    tmp_path, monkeypatch
) -> None:
    folder = tmp_path / "bench"
    folder.mkdir()
    shutil.copy(DATA / "qc-bench.yaml", folder / "qc.yaml")
    monkeypatch.chdir(tmp_path)
    workcell = load_workcell("bench/qc.yaml", make_host())
    assert workcell.path == folder / "qc.yaml"
    assert workcell.prediction.library == folder / "motions" / "qc.npz"


def test_absolute_library_path_is_kept(tmp_path) -> None:
    library = tmp_path / "elsewhere" / "lib.npz"
    path = write(tmp_path, MINIMAL + f"prediction: {{library: '{library}'}}\n")
    assert load_workcell(path, make_host()).prediction.library == library


def test_localizer_and_frame_defaults_are_filled_in(tmp_path) -> None:
    path = write(tmp_path, MINIMAL + "localizer: {}\nframe: {sensor_position: [0, 0, 1]}\n")
    workcell = load_workcell(path, make_host())
    assert workcell.localizer == {"method": "fov", "fov_deg": [57.0, 43.0]}
    assert workcell.frame == {"sensor_position": [0.0, 0.0, 1.0], "sensor_rpy_deg": [0.0, 0.0, 0.0]}


def test_pinhole_localizer_is_passed_through(tmp_path) -> None:
    text = MINIMAL + "localizer: {method: pinhole, fx: 525, fy: 525, cx: 319.5, cy: 239.5}\n"
    workcell = load_workcell(write(tmp_path, text), make_host())
    assert workcell.localizer == {"method": "pinhole", "fx": 525, "fy": 525, "cx": 319.5,
                                  "cy": 239.5}


def test_check_workcell_returns_the_workcell_and_its_warnings(tmp_path) -> None:
    text = MINIMAL + "  M: {center: [0.32, 0.00, 0.80], radius: 0.08, height: 0.10}\n"
    result = check_workcell(write(tmp_path, text), make_host())
    assert result.ok and result.errors == []
    assert [w.key_path for w in result.warnings] == ["areas.M"]
    assert list(result.workcell.areas) == ["N", "M"]


def test_the_example_in_the_docs_is_valid(tmp_path) -> None:
    """docs/workcell.md's first example uses first-party types; skip until they import."""
    docs = Path(__file__).parents[1] / "docs" / "workcell.md"
    example = re.search(r"```yaml\n(.*?)```", docs.read_text(encoding="utf-8"), re.S).group(1)
    host = load_host()
    needed = [("sensor", "replay"), ("robot", "kinematic"), ("task", "cycle"),
              ("output", "event-log")]
    missing = [t for kind, t in needed if host.component_type(kind, t) is None]
    if missing:
        pytest.skip(f"built-in types not available yet: {missing}")
    path = tmp_path / "qc.yaml"
    path.write_text(example, encoding="utf-8")
    # The recording it replays: without it, validate warns that `run` would need it.
    recording = re.search(r"positions: ([^,}\s]+)", example).group(1)
    (tmp_path / recording).parent.mkdir(parents=True, exist_ok=True)
    (tmp_path / recording).write_text("t,x,y,z\n")
    assert validate_file(path, host) == []
