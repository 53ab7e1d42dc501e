"""``reachflow teach base`` on the simulated cell: the pybullet arm moved through taught
joint states, a green ball on its TCP seen by the simulated Kinect (``pybullet-camera``)
through the colour-marker pose model, and the base solved from the pairs.

The scene is built from the plugin's example workcell (the truth); the file taught is
CELL, whose base is off by 14 cm and 25 degrees and written in flow style without
``base_rpy_deg``. The spots are 1.5 to 2.6 m from the camera.
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
import yaml

from reachflow.calibration.rigid import RigidTransform, rotation_angle_deg
from reachflow.cli import main
from reachflow.host import load_host
from reachflow.perception.projection import SensorPose
from reachflow.samples import HandSample
from reachflow.sensing import open_sensing
from reachflow.teach_areas import TeachSettings
from reachflow.teach_base import (
    BaseRequest,
    Rig,
    TeachBaseError,
    advancing,
    simulated_mover,
    teach_base,
)
from reachflow.teach_write import WorkcellFile
from reachflow.workcell import load_workcell

pytest.importorskip("pybullet")

TRUE_BASE = RigidTransform.from_position_rpy((0.7, 0.1, 0.0), (0.0, 0.0, 25.0))
SPOTS = ["s1", "s2", "s3", "s4", "s5", "s6"]
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "teach-base-sim.yaml"
SCENE = EXAMPLE.read_text()
TRUE_ROBOT = """\
robot:
  type: pybullet
  base_position: [0.7, 0.1, 0.0]
  base_rpy_deg: [0.0, 0.0, 25.0]
  tcp_offset_m: [0.0, 0.0, 0.08]      # the ball's centre, in the flange frame
  tool_marker: {radius_m: 0.03, rgb: [40, 200, 60]}
"""
assert TRUE_ROBOT in SCENE
CELL = SCENE.replace(TRUE_ROBOT, """\
robot: {type: pybullet, base_position: [0.6, 0.0, 0.0],   # taped
  tcp_offset_m: [0, 0, 0.08], tool_marker: {radius_m: 0.03, rgb: [40, 200, 60]}}
""")
FAST = TeachSettings(still_window_s=0.5, min_still_samples=5, min_samples=5)
REQUEST = BaseRequest(points=len(SPOTS), marker_radius_m=0.03, hold_s=0.6, settings=FAST)


class Bend:
    """Moves every seen position by ``offset`` while ``on``: a spot the marker slid at."""

    def __init__(self, offset: tuple[float, float, float]) -> None:
        self.offset = np.asarray(offset)
        self.on = False

    def __call__(self, samples: Iterator[HandSample | None]) -> Iterator[HandSample | None]:
        for s in samples:
            if self.on and s is not None and s.position is not None:
                x, y, z = (float(v) for v in np.add(s.position, self.offset))
                s = HandSample(s.t, (x, y, z), s.confidence)
            yield s


def teach(tmp_path: Path, answers: Callable[[str], str], request: BaseRequest = REQUEST,
          wrap=None, say=None):
    host = load_host()
    (tmp_path / "scene.yaml").write_text(SCENE)
    cell = tmp_path / "cell.yaml"
    if not cell.exists():
        cell.write_text(CELL)
    scene = load_workcell(tmp_path / "scene.yaml", host)
    target = WorkcellFile(cell, host)
    with open_sensing(scene, host, lambda event: None, robot=True) as sensing:
        samples = advancing(sensing.stream.samples(), sensing.clock)
        if wrap is not None:
            samples = wrap(samples)
        rig = Rig(sensing.robot, samples,
                  np.asarray(SensorPose.from_frame_key(scene.frame).position),
                  simulated_mover(sensing.robot, samples), tuple(scene.joint_states))
        return teach_base(target, rig, request, assume_yes=True, ask=answers,
                          say=say or (lambda line: None))


def spots_in_turn(names=SPOTS, then: list[str] | None = None) -> Callable[[str], str]:
    queue = list(names) + list(then or [])
    return lambda prompt: queue.pop(0) if queue else ""


def written_base(path: Path) -> RigidTransform:
    robot = yaml.safe_load(path.read_text())["robot"]
    return RigidTransform.from_position_rpy(robot["base_position"], robot["base_rpy_deg"])


def test_the_base_is_recovered_within_5_mm_and_written_keeping_the_file(tmp_path) -> None:
    lines: list[str] = []
    fit = teach(tmp_path, spots_in_turn(), say=lines.append)
    assert fit is not None and fit.rms_m < 0.003
    written = written_base(tmp_path / "cell.yaml")
    assert np.linalg.norm(written.translation - TRUE_BASE.translation) < 0.005
    assert rotation_angle_deg(written.rotation, TRUE_BASE.rotation) < 0.5
    text = (tmp_path / "cell.yaml").read_text()
    assert "base_position: [0.6, 0.0, 0.0],   # taped" not in text  # replaced ...
    assert "],   # taped\n  tcp_offset_m" in text  # ... in place, comment kept
    assert text.count("base_rpy_deg") == 1  # added to the flow mapping
    assert text.replace(text[text.index("robot:"):text.index("joint_states:")], "") == \
        CELL.replace(CELL[CELL.index("robot:"):CELL.index("joint_states:")], "")
    assert any(line.startswith("RMS residual") for line in lines)


def test_a_bent_spot_stands_out_by_its_residual_and_is_refused(tmp_path) -> None:
    bend = Bend((0.03, 0.0, -0.01))  # the marker seen 3 cm off at the third spot

    def answers(prompt: str) -> str:
        bend.on = len(asked) == 2
        asked.append(prompt)
        return SPOTS[len(asked) - 1] if len(asked) <= len(SPOTS) else ""

    asked: list[str] = []
    lines: list[str] = []
    with pytest.raises(TeachBaseError, match=r"spot 3 is \d+\.\d mm off the fit of the others"):
        teach(tmp_path, answers, wrap=bend, say=lines.append)
    assert any(line.startswith("spot 3 stands out") for line in lines)
    assert (tmp_path / "cell.yaml").read_text() == CELL


def test_a_bent_spot_measured_again_gives_the_true_base(tmp_path) -> None:
    bend = Bend((0.03, 0.0, -0.01))
    queue = [*SPOTS, "r", "s3"]  # six spots, then: measure spot 3 again, at s3

    def answers(prompt: str) -> str:
        bend.on = queue[0] == "s3" and len(queue) > 2  # only the first time at s3
        return queue.pop(0)

    fit = teach(tmp_path, answers, wrap=bend)
    assert fit is not None and fit.standing_out() is None
    written = written_base(tmp_path / "cell.yaml")
    assert np.linalg.norm(written.translation - TRUE_BASE.translation) < 0.005


def test_a_second_run_on_the_same_cell_changes_nothing(tmp_path) -> None:
    assert teach(tmp_path, spots_in_turn(SPOTS[:4]), BaseRequest(4, 0.03, 0.6, FAST))
    once = (tmp_path / "cell.yaml").read_text()
    lines: list[str] = []
    again = teach(tmp_path, spots_in_turn(SPOTS[:4]), BaseRequest(4, 0.03, 0.6, FAST),
                  say=lines.append)
    assert again is None and any("already holds this base pose" in line for line in lines)
    assert (tmp_path / "cell.yaml").read_text() == once


def test_the_command_line_on_the_simulated_cell(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # The scene is built from the file, so the file holds the truth it is taught against.
    path = tmp_path / "scene.yaml"
    path.write_text(SCENE)
    monkeypatch.setattr("sys.stdin", io.StringIO("\n".join(SPOTS[:4]) + "\n"))
    assert main(["teach", "base", str(path), "--points", "4", "--marker-radius", "0.03",
                 "--hold", "0.6", "--yes"]) == 0
    out = capsys.readouterr().out
    assert "RMS residual" in out and "wrote robot.base_position, robot.base_rpy_deg" in out
    assert math.dist(written_base(path).position, TRUE_BASE.position) < 0.005


def test_a_robot_that_cannot_report_its_tool_is_refused(tmp_path, capsys) -> None:
    path = tmp_path / "cell.yaml"
    path.write_text("reachflow: 1\nname: x\nsensor: {type: simulated-operator}\n"
                    "areas: {N: {center: [0.3, 0, 0.8], radius: 0.08, height: 0.1}}\n"
                    "robot: {type: kinematic}\njoint_states: {home: [0, 0, 0, 0, 0, 0]}\n")
    assert main(["teach", "base", str(path)]) == 1
    err = capsys.readouterr().err
    assert "robot.type: kinematic cannot report its tool position" in err
    assert err.count("\n") == 1
