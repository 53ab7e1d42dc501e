"""The ur-rtde robot reports its tool position (ToolPosition) from the controller's
actual TCP pose, read over RTDE from the fake controller, and ``teach base`` writes the
base pose it finds into a ur-rtde robot's options."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import yaml
from reachflow_ur.options import UrSettings
from ur_test_support import HOME, make_robot, opened, start_fake

from reachflow.api import ToolPosition
from reachflow.calibration.rigid import RigidTransform, rotation_angle_deg
from reachflow.host import load_host
from reachflow.samples import HandSample
from reachflow.teach_areas import TeachSettings
from reachflow.teach_base import BaseRequest, Rig, teach_base
from reachflow.teach_write import WorkcellFile
from reachflow.workcell import validate_file

pytestmark = pytest.mark.xdist_group("ur-fake-controller")

ZERO = [0.0] * 6
UPRIGHT = [0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, 0.0]
SPOTS = [
    [0.3, -1.2, 1.7, -2.0, -1.5, 0.0],
    [-0.5, -1.4, 1.9, -2.1, -1.5, 0.0],
    [0.9, -0.9, 1.3, -1.9, -1.5, 0.0],
    [0.1, -1.8, 1.2, -1.0, -1.5, 0.0],
    [-0.9, -1.0, 2.1, -2.6, -1.5, 0.0],
]
CELL = """\
reachflow: 1
name: bench-3
sensor: {type: simulated-operator}
areas:
  N: {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
robot: {type: ur-rtde, host: 127.0.0.1}   # the CB3 in bench 3
joint_states:
  home: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
"""


def steer_to(fake, q) -> None:
    assert fake.steer("fake q " + " ".join(map(str, q))) == "ok"
    time.sleep(0.05)  # a few RTDE packages later


def test_the_tool_position_is_the_controllers_tcp_in_its_base_frame(fake_controller) -> None:
    fake = start_fake(fake_controller, {"q": ZERO})
    robot, _ = make_robot({"host": "127.0.0.1"})
    assert ToolPosition in type(robot).provides
    with opened(robot):
        time.sleep(0.05)
        # From UR's DH table by hand (the fake streams a UR10's): lying along -x at zero,
        # standing up at d1 + |a2| + |a3| + d5 with the tool y at -(d4 + d6).
        assert robot.tool_position() == pytest.approx((-1.1843, -0.256141, 0.0116), abs=1e-6)
        steer_to(fake, UPRIGHT)
        assert robot.tool_position() == pytest.approx((0.0, -0.256141, 1.4273), abs=1e-6)


def test_base_pose_options_are_declared_like_the_pybullet_robots(tmp_path: Path) -> None:
    path = tmp_path / "cell.yaml"
    path.write_text(CELL.replace("host: 127.0.0.1}", "host: 127.0.0.1, base_position: "
                                 "[1.2, 0, 0.7], base_rpy_deg: [0, 0, 180]}"))
    assert [d for d in validate_file(path, load_host()) if d.is_error] == []
    parsed = UrSettings.from_options({"host": "h", "base_position": [1.2, 0, 0.7]})
    assert parsed.base_position == (1.2, 0.0, 0.7) and parsed.base_rpy_deg == (0.0, 0.0, 0.0)
    path.write_text(CELL.replace("host: 127.0.0.1}", "host: 127.0.0.1, base_rpy_deg: [0, 0]}"))
    assert any("base_rpy_deg" in d.format() for d in validate_file(path, load_host()))


def test_teach_base_against_the_fake_controller_writes_the_base(
    fake_controller, tmp_path: Path
) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME)})
    truth = RigidTransform.from_position_rpy((1.3, -0.1, 0.72), (0.0, 0.0, 170.0))
    robot, _ = make_robot({"host": "127.0.0.1"})
    rng = np.random.default_rng(3)

    def sensor() -> Iterator[HandSample]:
        """Sees the tool where it truly is, with a Kinect's few millimetres of noise."""
        t = 0.0
        while True:
            t += 1 / 30
            x, y, z = truth.apply(robot.tool_position()) + rng.normal(0.0, 0.002, 3)
            yield HandSample(t, (float(x), float(y), float(z)))

    spots = iter(SPOTS)

    def ask(prompt: str) -> str:
        if prompt.startswith("["):
            steer_to(fake, next(spots))  # freedrive to the next spot
        return ""

    path = tmp_path / "cell.yaml"
    path.write_text(CELL)
    with opened(robot):
        rig = Rig(robot, sensor(), np.array([0.0, -1.5, 1.5]))
        fit = teach_base(WorkcellFile(path, load_host()), rig,
                         BaseRequest(len(SPOTS), 0.0, 1.0, TeachSettings()),
                         assume_yes=True, ask=ask, say=lambda line: None)
    assert fit is not None
    text = path.read_text()
    assert "robot: {type: ur-rtde, host: 127.0.0.1, base_position: [" in text
    assert text.endswith("]}   # the CB3 in bench 3\n" + CELL.split("# the CB3 in bench 3\n")[1])
    robot_key = yaml.safe_load(text)["robot"]
    written = RigidTransform.from_position_rpy(robot_key["base_position"],
                                               robot_key["base_rpy_deg"])
    assert np.linalg.norm(written.translation - truth.translation) < 0.005
    assert rotation_angle_deg(written.rotation, truth.rotation) < 0.5
