"""Writing a joint state into a workcell changes that entry and nothing else."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest
from reachflow_ur.yaml_edit import (
    YamlEditError,
    format_radians,
    set_joint_state,
    write_atomically,
)

CELL = """\
# yaml-language-server: $schema=../schemas/workcell.schema.json
reachflow: 1
name: qc-bench   # the thesis' bench

robot: {type: ur-rtde, host: 192.168.56.101}
joint_states:               # radians, taught in freedrive
  home:        [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]   # rest pose
  qc1_in:      [-0.6, -1.1, 1.7, -2.1, -1.571, 0.0]
# the QC2 station is taught later
motions:
  home_to_qc1: [home, qc1_in]
outputs:
  - {type: event-log, path: run.jsonl}
"""
NEW = [0.123456, -1.5707963, 1.7, -2.10004, -1.571, -0.00001]
NEW_TEXT = "[0.1235, -1.5708, 1.7, -2.1, -1.571, 0.0]"


def changed_lines(before: str, after: str) -> list[tuple[str, str]]:
    a, b = before.splitlines(), after.splitlines()
    assert len(a) == len(b)
    return [(x, y) for x, y in zip(a, b, strict=True) if x != y]


def test_radians_are_written_to_four_decimals_without_minus_zero() -> None:
    assert format_radians(0.9) == "0.9"
    assert format_radians(-1.5707963) == "-1.5708"
    assert format_radians(-0.00001) == "0.0"
    assert format_radians(2) == "2.0"


def test_replacing_an_entry_keeps_its_alignment_and_comment_and_every_other_line() -> None:
    after = set_joint_state(CELL, "home", NEW, "cell.yaml")
    assert changed_lines(CELL, after) == [(
        "  home:        [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]   # rest pose",
        f"  home:        {NEW_TEXT}   # rest pose",
    )]


def test_a_new_entry_goes_after_the_last_one_with_the_same_indentation() -> None:
    after = set_joint_state(CELL, "qc2_in", NEW, "cell.yaml")
    lines = after.splitlines()
    index = lines.index(f"  qc2_in: {NEW_TEXT}")
    assert lines[index - 1].startswith("  qc1_in:")
    assert lines[index + 1] == "# the QC2 station is taught later"
    assert [line for line in lines if line != f"  qc2_in: {NEW_TEXT}"] == CELL.splitlines()


def test_a_block_style_entry_stays_block_style_with_its_comments() -> None:
    # Only the numbers change: the comment on the base joint's line still describes it.
    text = "reachflow: 1\njoint_states:\n  home:\n    - 0.0   # base\n    - 1.0\n  x: [1.0]\n"
    after = set_joint_state(text, "home", [0.5, 0.25], "cell.yaml")
    assert after == (
        "reachflow: 1\njoint_states:\n  home:\n    - 0.5   # base\n    - 0.25\n  x: [1.0]\n"
    )


def test_a_file_without_joint_states_gets_the_section_at_the_end() -> None:
    text = "reachflow: 1\nname: x   # keep me"  # no newline at the end either
    after = set_joint_state(text, "home", [0.0, 1.0], "cell.yaml")
    assert after.startswith("reachflow: 1\nname: x   # keep me\n")
    assert after.endswith("joint_states:                   # radians\n  home: [0.0, 1.0]\n")


def test_an_empty_joint_states_key_gets_its_first_entry() -> None:
    text = "reachflow: 1\njoint_states:   # none yet\nmotions: {}\n"
    after = set_joint_state(text, "home", [1.0], "cell.yaml")
    assert after == "reachflow: 1\njoint_states:   # none yet\n  home: [1.0]\nmotions: {}\n"


def test_an_unusual_layout_falls_back_to_ruamel_and_keeps_the_comments() -> None:
    text = "# top comment\nreachflow: 1\njoint_states: {home: [0.0]}   # flow style\n"
    after = set_joint_state(text, "qc1_in", [1.0, 2.0], "cell.yaml")
    assert "# top comment" in after and "# flow style" in after
    assert "qc1_in: [1.0, 2.0]" in after and "home: [0.0]" in after


def test_bad_names_and_bad_files_are_one_line_errors() -> None:
    with pytest.raises(YamlEditError, match="not a joint-state name"):
        set_joint_state(CELL, "1st", NEW, "cell.yaml")
    with pytest.raises(YamlEditError) as info:
        set_joint_state("reachflow: 1\nname: [unclosed\n", "home", NEW, "cell.yaml")
    assert str(info.value).startswith("cell.yaml:")
    assert "\n" not in str(info.value)
    with pytest.raises(YamlEditError, match="joint_states: expected a mapping"):
        set_joint_state("joint_states: [1, 2]\n", "home", NEW, "cell.yaml")


def test_atomic_write_replaces_the_file_keeps_its_mode_and_leaves_no_temp_files(
    tmp_path: Path,
) -> None:
    path = tmp_path / "cell.yaml"
    path.write_text(CELL)
    os.chmod(path, 0o640)
    write_atomically(path, "reachflow: 1\n")
    assert path.read_text() == "reachflow: 1\n"
    assert stat.S_IMODE(path.stat().st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["cell.yaml"]


def test_atomic_write_through_a_link_replaces_the_target_and_keeps_the_link(
    tmp_path: Path,
) -> None:
    target = tmp_path / "cells" / "real.yaml"
    target.parent.mkdir()
    target.write_text(CELL)
    link = tmp_path / "cell.yaml"
    link.symlink_to(target)
    write_atomically(link, "reachflow: 1\n")
    assert link.is_symlink()
    assert target.read_text() == "reachflow: 1\n"
