"""The ur-rtde options are validated with the workcell (located errors), and workcells it
cannot serve are refused before it connects to anything."""

from __future__ import annotations

from pathlib import Path

import pytest
from ur_test_support import make_robot, workcell

from reachflow.components import ComponentError
from reachflow.host import load_host
from reachflow.workcell import validate_file

CELL = """\
reachflow: 1
name: ur-options
sensor: {{type: replay, positions: session.csv}}
areas:
  QC1_in: {{center: [0.7, -0.35, 0.8], radius: 0.08, height: 0.1, critical: true}}
robot:
  type: ur-rtde
  host: 192.168.56.101
{extra}joint_states:
  home: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  qc1_in: [0.9, -1.2, 1.8, -2.1, -1.571, 0.0]
critical_map: {{qc1_in: QC1_in}}
"""


def errors(tmp_path: Path, extra: str) -> list[str]:
    path = tmp_path / "cell.yaml"
    path.write_text(CELL.format(extra=extra))
    (tmp_path / "session.csv").write_text("t,x,y,z\n0,0,0,0\n")
    return [d.format() for d in validate_file(path, load_host()) if d.is_error]


def test_the_documented_options_validate(tmp_path: Path) -> None:
    extra = ("  mode: slow\n  target_register: 12\n  slow_fraction: 0.01\n"
             "  frequency: 500\n  speed: 0.6\n")
    assert errors(tmp_path, extra) == []


@pytest.mark.parametrize(
    ("extra", "line", "key"),
    [
        ("  slow_fraction: 0.0\n", 9, "robot.slow_fraction"),
        ("  target_register: 5\n", 9, "robot.target_register"),
        ("  mode: pause\n", 9, "robot.mode"),
        ("  frequency: 1000\n", 9, "robot.frequency"),
    ],
)
def test_bad_options_are_located(tmp_path: Path, extra: str, line: int, key: str) -> None:
    found = errors(tmp_path, extra)
    assert len(found) == 1, found
    assert found[0].startswith(f"{tmp_path / 'cell.yaml'}:{line}:")
    assert f" {key}:" in found[0]


def test_a_misspelt_option_gets_a_suggestion(tmp_path: Path) -> None:
    found = errors(tmp_path, "  target_regster: 12\n")
    assert len(found) == 1 and "target_register" in found[0]


def test_no_joint_states_is_refused_with_the_teach_command_as_advice() -> None:
    robot, _ = make_robot({"host": "127.0.0.1"}, cell=workcell(joint_states={}))
    with pytest.raises(ComponentError, match="reachflow teach joints"):
        robot.open()


def test_joint_states_must_have_six_joints() -> None:
    robot, _ = make_robot({"host": "127.0.0.1"}, cell=workcell(joint_states={"home": (0.0,)}))
    with pytest.raises(ComponentError, match="6 joints"):
        robot.open()


def test_a_task_in_a_pendant_mode_is_refused(tmp_path: Path) -> None:
    found = errors(tmp_path, "  mode: supervise\n")
    assert found == []
    path = tmp_path / "cell.yaml"
    path.write_text(path.read_text() + "task: {type: cycle}\n")
    found = [d.format() for d in validate_file(path, load_host()) if d.is_error]
    assert len(found) == 1 and "mode: drive" in found[0] and " task.type: " in found[0]
