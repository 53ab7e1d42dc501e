"""Validation phases 1-6: every problem located, explained, and reported in one round."""

from __future__ import annotations

import pytest
from test_workcell_fakes import MINIMAL, add_failed_plugin, make_host, write

from reachflow.components import Source
from reachflow.workcell import WorkcellInvalid, load_workcell, validate_file


@pytest.fixture
def host():
    return make_host()


def lines_for(tmp_path, host, text: str) -> list[str]:
    path = write(tmp_path, text)
    return [d.format().removeprefix(f"{path}:") for d in validate_file(path, host)]


# ------------------------------------------------------------------ phase 1-2: shape, version


def test_empty_file(tmp_path, host) -> None:
    (line,) = lines_for(tmp_path, host, "# nothing yet\n")
    assert line.startswith("1:1: the file is empty;")
    assert "reachflow: 1" in line


def test_list_at_top_level(tmp_path, host) -> None:
    (line,) = lines_for(tmp_path, host, "- reachflow: 1\n- sensor: {type: replay}\n")
    assert line.startswith("1:1: the file holds a list; a workcell is a mapping")


def test_missing_version(tmp_path, host) -> None:
    (line,) = lines_for(tmp_path, host, "sensor: {type: replay, positions: a.csv}\n")
    assert line == "1:1: missing the format version; add 'reachflow: 1' as the first line"


def test_future_version(tmp_path, host) -> None:
    (line,) = lines_for(tmp_path, host, "name: x\nreachflow: 2\n")
    assert line.startswith("2:12: reachflow: format version 2 is newer than this reachflow")
    assert "upgrade reachflow" in line


@pytest.mark.parametrize("value", ["'1'", "true", "1.0"])
def test_version_must_be_an_integer(tmp_path, host, value: str) -> None:
    (line,) = lines_for(tmp_path, host, f"reachflow: {value}\n")
    assert line.startswith("1:12: reachflow: ")
    assert "is not a format version; expected an integer" in line


# ------------------------------------------------------------------ phase 3: component types

UNKNOWN_TYPES = """
reachflow: 1
sensor: {type: replai}
areas:
  N: {center: [0.3, 0, 0.8], radius: -1, height: 0.1}
robot: {type: pybullet}
outputs:
  - {type: event-log, path: run.jsonl}
  - {type: replay}
"""


def test_unknown_types_are_all_reported_with_what_is_installed(tmp_path, host) -> None:
    lines = lines_for(tmp_path, host, UNKNOWN_TYPES)
    assert lines == [
        "2:16: sensor.type: unknown sensor type 'replai'; did you mean 'replay'? "
        "installed: replay, simulated-operator",
        "5:15: robot.type: unknown robot type 'pybullet'; installed: fake-arm, seven-axis "
        "(its plugin: pip install reachflow-pybullet)",
        "8:12: outputs[1].type: unknown output type 'replay'; installed: event-log; "
        "'replay' is a sensor type: write it under sensor",
    ]
    # Phase 4 did not run: the negative radius on line 4 is not reported yet.
    assert not any("radius" in line for line in lines)


def test_a_type_whose_plugin_failed_to_import_names_that_plugin(tmp_path, host) -> None:
    add_failed_plugin(host, "pybullet", "reachflow-pybullet",
                      "ModuleNotFoundError: No module named 'pybullet'")
    lines = lines_for(tmp_path, host, MINIMAL + "robot: {type: pybullet, gui: true}\n")
    assert lines == [
        "5:15: robot.type: robot type 'pybullet' is not available: plugin 'pybullet' "
        "(reachflow-pybullet) failed to load: ModuleNotFoundError: No module named "
        "'pybullet'; fix or reinstall that plugin; installed robot types: fake-arm, seven-axis"
    ]


def test_a_plugin_with_a_broken_options_schema_is_blamed(tmp_path) -> None:
    class Broken(Source):
        type_name = "broken"
        options_schema = {"type": "object", "properties": {"rate": {"type": "nmber"}}}

    host = make_host(Broken)
    (line,) = lines_for(tmp_path, host, "reachflow: 1\nsensor: {type: broken}\nareas: {}\n")
    assert line.startswith("2:16: sensor.type: sensor type 'broken' cannot be checked: ")
    assert "plugin 'fakes'" in line


# ------------------------------------------------------------------ phase 4: schema

SCHEMA_ERRORS = """
reachflow: 1
sensor: {type: replay, positions: s.csv, realtim: true}
areas:
  N:      {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  QC1_in: {center: [0.70, -0.35, 0.80], radius: -0.08, height: 0.10, critcal: true}
  B:      {center: [0.3, 0], radius: big, height: 0.1}
prediction: {learn: onlin}
trackng: {ttl_s: 2}
outputs:
  - {type: event-log}
"""


def test_every_schema_error_of_the_file_is_reported_once_with_its_location(
    tmp_path, host
) -> None:
    lines = lines_for(tmp_path, host, SCHEMA_ERRORS)
    assert lines == [
        "2:42: sensor.realtim: unknown key 'realtim'; did you mean 'realtime'? "
        "allowed keys: positions, realtime, type",
        "5:49: areas.QC1_in.radius: -0.08 is too small; expected a number > 0 "
        "(radius of the cylinder, in metres)",
        "5:70: areas.QC1_in.critcal: unknown key 'critcal'; did you mean 'critical'? "
        "allowed keys: center, radius, height, critical",
        "6:20: areas.B.center: has 2 items; expected a list of 3 numbers "
        "(centre of the cylinder, [x, y, z] in metres in the workcell frame)",
        "6:38: areas.B.radius: 'big' is a string; expected a number > 0 "
        "(radius of the cylinder, in metres)",
        "7:21: prediction.learn: 'onlin' is not allowed; did you mean 'online'? expected one "
        "of 'online', 'frozen' (`online`: a motion class seen for the first time is learnt "
        "(and saved to the library); `frozen`: the library is only read)",
        "8:1: trackng: unknown key 'trackng'; did you mean 'tracking'? allowed keys: "
        "reachflow, name, sensor, pose_model, localizer, frame, areas, tracking, prediction, "
        "robot, joint_states, motions, critical_map, reactions, task, guard, outputs "
        "(or an extension key starting with 'x-')",
        "10:5: outputs[0]: missing required key 'path': a string (JSON-lines file to write)",
    ]


def test_missing_required_top_level_keys(tmp_path, host) -> None:
    lines = lines_for(tmp_path, host, "reachflow: 1\nname: bench\n")
    assert len(lines) == 2
    assert lines[0].startswith("1:1: missing required key 'areas': a mapping")
    assert lines[1].startswith("1:1: missing required key 'sensor': a mapping")


def test_no_areas_and_bad_area_names(tmp_path, host) -> None:
    text = "reachflow: 1\nsensor: {type: replay, positions: a.csv}\nareas: {}\n"
    (line,) = lines_for(tmp_path, host, text)
    assert line.startswith("3:8: areas: has 0 entries; expected a mapping")
    text = (
        "reachflow: 1\nsensor: {type: replay, positions: a.csv}\nareas:\n"
        "  2nd: {center: [0, 0, 0], radius: 1, height: 1}\n"
    )
    (line,) = lines_for(tmp_path, host, text)
    assert line.startswith("4:3: areas.2nd: '2nd' is not a valid name; expected an area name")


def test_component_options_are_checked_against_the_type(tmp_path, host) -> None:
    text = MINIMAL + "robot: {type: fake-arm, speed: 1.5}\ntask: {type: cycle, motions: [1]}\n"
    assert lines_for(tmp_path, host, text) == [
        "5:32: robot.speed: 1.5 is too large; expected a number > 0 and <= 1 "
        "(fraction of full speed)",
        "6:31: task.motions[0]: 1 is a number; expected a string",
    ]


def test_resume_after_s_belongs_to_the_core_for_any_task(tmp_path, host) -> None:
    ok = MINIMAL + "task: {type: cycle, resume_after_s: 0.5}\n"
    assert lines_for(tmp_path, host, ok) == []
    bad = MINIMAL + "task: {type: cycle, resume_after_s: -1}\n"
    (line,) = lines_for(tmp_path, host, bad)
    assert line.startswith("5:37: task.resume_after_s: -1 is too small; expected a number >= 0")


def test_component_written_as_a_bare_string(tmp_path, host) -> None:
    text = "reachflow: 1\nsensor: replay\nareas: {N: {center: [0, 0, 0], radius: 1, height: 1}}\n"
    (line,) = lines_for(tmp_path, host, text)
    assert line.startswith("2:9: sensor: 'replay' is a string; expected a mapping")


def test_pinhole_intrinsics_are_given_all_together_or_not_at_all(tmp_path, host) -> None:
    # Half a set of intrinsics is a mistake, whichever keys were given.
    text = MINIMAL + "localizer: {method: pinhole, fx: 525, fy: 525}\n"
    lines = lines_for(tmp_path, host, text)
    together = "fx, fy, cx and cy go together; give all of them, or none"
    assert lines == [
        f"5:1: localizer: missing key 'cx': {together}",
        f"5:1: localizer: missing key 'cy': {together}",
    ]


def test_a_pinhole_localizer_without_intrinsics_uses_the_sensors_own(tmp_path, host) -> None:
    # No intrinsics: the frames' own (a Kinect's, a bag's CameraInfo) are used, so the
    # file is valid. MINIMAL replays positions, so the localizer is unused: only a warning.
    lines = lines_for(tmp_path, host, MINIMAL + "localizer: {method: pinhole}\n")
    assert all("warning" in line for line in lines) and lines


def test_extension_keys_are_allowed(tmp_path, host) -> None:
    assert lines_for(tmp_path, host, MINIMAL + "x-notes: {owner: bench 3}\n") == []


# ------------------------------------------------------------------ phase 5: references

ROBOT = """
reachflow: 1
sensor: {type: replay, positions: s.csv}
areas:
  N:      {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  QC1_in: {center: [0.70, -0.35, 0.80], radius: 0.08, height: 0.10, critical: true}
robot: {type: fake-arm}
joint_states:
  home:   [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  qc1_in: [0.9, -1.2, 1.8, -2.1, -1.571]
motions:
  home_to_qc1: [home, qc1_inn]
critical_map:
  qc1_in: N
  hme: QC1_in
  home: QC1
"""


def test_cross_references_are_all_reported(tmp_path, host) -> None:
    assert lines_for(tmp_path, host, ROBOT) == [
        "9:11: joint_states.qc1_in: has 5 joint angles; robot type 'fake-arm' has 6 joints "
        "(write 6 angles in radians, one per joint)",
        "11:23: motions.home_to_qc1[1]: unknown joint state 'qc1_inn'; did you mean 'qc1_in'?",
        "13:11: critical_map.qc1_in: area 'N' is not critical, so the robot would never be "
        "paused for it; add 'critical: true' to areas.N, or map 'qc1_in' to null",
        "14:3: critical_map.hme: unknown joint state 'hme'; did you mean 'home'?",
        "15:9: critical_map.home: unknown area 'QC1'; did you mean 'QC1_in'? "
        "critical areas: QC1_in",
    ]


def test_joint_count_comes_from_the_robot_type(tmp_path, host) -> None:
    text = MINIMAL + "robot: {type: seven-axis}\njoint_states:\n  home: [0, 0, 0, 0, 0, 0]\n"
    (line,) = lines_for(tmp_path, host, text)
    assert line.startswith("7:9: joint_states.home: has 6 joint angles; robot type "
                           "'seven-axis' has 7 joints")
    seven = MINIMAL + "robot: {type: seven-axis}\njoint_states:\n  home: [0, 0, 0, 0, 0, 0, 0]\n"
    assert lines_for(tmp_path, host, seven) == []


def test_motions_without_any_joint_states(tmp_path, host) -> None:
    (line,) = lines_for(tmp_path, host, MINIMAL + "motions:\n  m: [home]\n")
    assert line == (
        "6:7: motions.m[0]: unknown joint state 'home'; the workcell has no joint_states: "
        "add them"
    )


# ------------------------------------------------------------------ phase 6: warnings

WARNINGS = """
reachflow: 1
sensor: {type: replay, positions: s.csv}
areas:
  A: {center: [0.00, 0, 0.8], radius: 0.10, height: 0.1, critical: true}
  B: {center: [0.15, 0, 0.8], radius: 0.10, height: 0.1}
  C: {center: [0.60, 0, 0.8], radius: 0.10, height: 0.1, critical: true}
robot: {type: fake-arm}
joint_states:
  a: [0, 0, 0, 0, 0, 0]
critical_map:
  a: A
"""


def test_overlaps_and_unmapped_critical_areas_are_warnings_not_errors(tmp_path, host) -> None:
    path = write(tmp_path, WARNINGS)
    diagnostics = validate_file(path, host)
    assert [(d.line, d.col, d.key_path, d.severity) for d in diagnostics] == [
        (5, 3, "areas.B", "warning"),
        (6, 3, "areas.C", "warning"),
    ]
    assert "overlaps area 'A' (centres 0.150 m apart, radii 0.1 + 0.1 m)" in diagnostics[0].message
    assert diagnostics[0].format().startswith(f"{path}:5:3: areas.B: warning: area 'B'")
    assert "critical area 'C' is not the target of any joint state" in diagnostics[1].message
    workcell = load_workcell(path, host)  # warnings do not stop loading
    assert list(workcell.areas) == ["A", "B", "C"]


def test_areas_that_touch_but_do_not_share_volume_give_no_warning(tmp_path, host) -> None:
    text = WARNINGS.replace("0.15, 0, 0.8], radius: 0.10", "0.20, 0, 0.8], radius: 0.10")
    text = text.replace("critical_map:\n  a: A\n", "critical_map:\n  a: A\n  b: C\n")
    second_state = "  a: [0, 0, 0, 0, 0, 0]\n  b: [1, 0, 0, 0, 0, 0]\n"
    text = text.replace("  a: [0, 0, 0, 0, 0, 0]\n", second_state)
    assert lines_for(tmp_path, host, text) == []


def test_a_predict_only_workcell_does_not_warn_about_unmapped_critical_areas(
    tmp_path, host
) -> None:
    text = MINIMAL + "  Q: {center: [1, 0, 0.8], radius: 0.1, height: 0.1, critical: true}\n"
    assert lines_for(tmp_path, host, text) == []


# ------------------------------------------------------------------ loading


def test_load_workcell_raises_with_every_diagnostic(tmp_path, host) -> None:
    path = write(tmp_path, SCHEMA_ERRORS)
    with pytest.raises(WorkcellInvalid) as caught:
        load_workcell(path, host)
    assert len(caught.value.diagnostics) == 8
    assert str(caught.value).splitlines()[0].startswith(f"{path}:2:42: sensor.realtim:")


def test_unreadable_file_is_a_diagnostic_not_an_exception(tmp_path, host) -> None:
    (d,) = validate_file(tmp_path / "missing.yaml", host)
    assert d.is_error and d.message == "no such file; check the path"


def test_a_key_left_empty_says_so(tmp_path, host) -> None:
    (line,) = lines_for(tmp_path, host, MINIMAL + "outputs:\n")
    assert line.startswith("5:9: outputs: the value is empty; expected a list")
