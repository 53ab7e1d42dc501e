"""Setting number lists in a workcell: replaced in place when written, added in the style
of the mapping that gains them when not; nothing else changes."""

from __future__ import annotations

import pytest
import yaml

from reachflow.workcell.edit import YamlEditError
from reachflow.workcell.insert import set_number_lists

FRAME = {("frame", "sensor_position"): ["0.100", "-0.200", "1.300"],
         ("frame", "sensor_rpy_deg"): ["0.00", "24.50", "90.00"]}
EXPECTED_FRAME = {"sensor_position": [0.1, -0.2, 1.3], "sensor_rpy_deg": [0.0, 24.5, 90.0]}

CELL = """\
# bench 3
reachflow: 1
name: bench   # the name

areas:
  N: {center: [0.3, 0.0, 0.8], radius: 0.08, height: 0.1}   # neutral
robot: {type: pybullet, base_position: [1.35, 0.0, 0.72]}  # the arm
# trailing comment
"""


def data(text: str) -> dict:
    return yaml.safe_load(text)


def test_a_missing_top_level_key_is_added_as_a_block_and_nothing_else_changes() -> None:
    edited = set_number_lists(CELL, "c.yaml", FRAME)
    assert data(edited) == {**data(CELL), "frame": EXPECTED_FRAME}
    assert edited.startswith(CELL.split("# trailing comment")[0])
    assert "frame:\n  sensor_position: [0.100, -0.200, 1.300]\n" in edited
    assert edited.endswith("# trailing comment\n")


def test_a_key_missing_from_a_flow_mapping_goes_before_its_brace() -> None:
    edits = {("robot", "base_position"): ["1.400", "0.010", "0.700"],
             ("robot", "base_rpy_deg"): ["0.00", "0.00", "-3.50"]}
    edited = set_number_lists(CELL, "c.yaml", edits)
    assert ("robot: {type: pybullet, base_position: [1.400, 0.010, 0.700], "
            "base_rpy_deg: [0.00, 0.00, -3.50]}  # the arm\n") in edited
    expected = data(CELL)
    expected["robot"].update(base_position=[1.4, 0.01, 0.7], base_rpy_deg=[0.0, 0.0, -3.5])
    assert data(edited) == expected


@pytest.mark.parametrize(
    ("text", "edits", "expected"),
    [
        pytest.param(  # a missing key joins a block mapping at its indentation
            "reachflow: 1\nrobot:\n    type: pybullet   # sim\n    speed: 1.0\nname: x\n",
            {("robot", "base_rpy_deg"): ["1", "2", "3"]},
            "reachflow: 1\nrobot:\n    type: pybullet   # sim\n    speed: 1.0\n"
            "    base_rpy_deg: [1, 2, 3]\nname: x\n",
            id="block",
        ),
        pytest.param(  # one key replaced in place, the other added, in one edit
            "frame:   # where the Kinect is\n  sensor_position: [0, 0, 1]   # taped\nname: x\n",
            FRAME,
            "frame:   # where the Kinect is\n  sensor_position: [0.100, -0.200, 1.300]   # taped\n"
            "  sensor_rpy_deg: [0.00, 24.50, 90.00]\nname: x\n",
            id="replace-and-add",
        ),
    ],
)
def test_the_edited_text_is_the_old_text_with_only_the_numbers_written(text, edits, expected):
    assert set_number_lists(text, "c.yaml", edits) == expected


def test_line_endings_and_a_missing_final_newline_are_respected() -> None:
    text = "reachflow: 1\r\nname: x"
    edited = set_number_lists(text, "c.yaml", FRAME)
    assert edited.startswith("reachflow: 1\r\nname: x\r\nframe:\r\n")
    assert "\n" not in edited.replace("\r\n", "")
    assert data(edited)["frame"] == EXPECTED_FRAME


def test_a_mapping_merged_from_an_anchor_is_refused() -> None:
    text = "base: &b {type: pybullet}\nrobot: {<<: *b, speed: 1.0}\n"
    with pytest.raises(YamlEditError, match=r"c.yaml:2: robot: takes keys from an anchor"):
        set_number_lists(text, "c.yaml", {("robot", "base_position"): ["0", "0", "0"]})


def test_a_mapping_used_through_an_alias_elsewhere_is_refused() -> None:
    text = "a: &r {type: pybullet}\nrobot: *r\n"
    with pytest.raises(YamlEditError, match="anchor used elsewhere"):
        set_number_lists(text, "c.yaml", {("robot", "base_position"): ["0", "0", "0"]})


def test_a_key_that_is_not_a_mapping_is_refused_with_what_to_write() -> None:
    with pytest.raises(YamlEditError, match=r"frame: expected a mapping"):
        set_number_lists("name: x\nframe: null\n", "c.yaml", FRAME)
