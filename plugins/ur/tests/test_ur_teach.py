"""``reachflow teach joints`` without a controller: confirmation, errors, what is written."""

from __future__ import annotations

from pathlib import Path

import pytest
from reachflow_ur.teach import TeachError, teach_joints

from reachflow.cli import main

CELL = """\
reachflow: 1
name: teach   # comment survives
robot: {type: ur-rtde, host: 10.0.0.9}
joint_states:
  home: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]   # rest
"""
POSE = (0.11, -1.2, 1.8, -2.1, -1.5, 0.25)


def cell(tmp_path: Path, text: str = CELL) -> Path:
    path = tmp_path / "cell.yaml"
    path.write_text(text)
    return path


def reader(calls: list[tuple]):
    def read(host: str, frequency: float | None) -> tuple[float, ...]:
        calls.append((host, frequency))
        return POSE

    return read


def test_declining_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = cell(tmp_path)
    calls: list[tuple] = []
    status = teach_joints(path, "qc1_in", read=reader(calls), ask=lambda prompt: "n")
    assert status == 1
    assert path.read_text() == CELL
    assert calls == [("10.0.0.9", None)]
    out = capsys.readouterr().out
    assert "joint_states.qc1_in: [0.11, -1.2, 1.8, -2.1, -1.5, 0.25]" in out
    assert "not written" in out


def test_confirming_replaces_the_entry_and_shows_the_old_value(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = cell(tmp_path)
    prompts: list[str] = []

    def ask(prompt: str) -> str:
        prompts.append(prompt)
        return "yes"

    assert teach_joints(path, "home", read=reader([]), ask=ask) == 0
    assert prompts == [f"Write joint_states.home to {path}? [y/N] "]
    assert "replaces: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]" in capsys.readouterr().out
    assert path.read_text() == CELL.replace(
        "[0.0, -1.571, 1.571, -1.571, -1.571, 0.0]", "[0.11, -1.2, 1.8, -2.1, -1.5, 0.25]"
    )


def test_no_input_counts_as_no(tmp_path: Path) -> None:
    path = cell(tmp_path)

    def eof(prompt: str) -> str:
        raise EOFError

    assert teach_joints(path, "x", read=reader([]), ask=eof) == 1
    assert path.read_text() == CELL


def test_the_host_option_wins_and_a_robot_of_another_type_needs_it(tmp_path: Path) -> None:
    path = cell(tmp_path, CELL.replace("{type: ur-rtde, host: 10.0.0.9}", "{type: kinematic}"))
    with pytest.raises(TeachError, match="--host") as info:
        teach_joints(path, "x", read=reader([]), assume_yes=True)
    assert info.value.code == 2
    calls: list[tuple] = []
    assert teach_joints(path, "x", host="10.0.0.7", read=reader(calls), assume_yes=True) == 0
    assert calls == [("10.0.0.7", None)]


def test_errors_through_the_command_line_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "nope.yaml"
    assert main(["teach", "joints", str(missing), "home", "--yes"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"reachflow: error: {missing}: no such file; check the path"
    path = cell(tmp_path)
    assert main(["teach", "joints", str(path), "9lives", "--yes"]) == 2
    assert "not a joint-state name" in capsys.readouterr().err
    assert path.read_text() == CELL
