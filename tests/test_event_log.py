"""The event-log output: strict JSON Lines, in order, appearing atomically at close."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pluggy
import pytest

from reachflow import PROJECT_NAME, hookspecs
from reachflow.builtins import event_log
from reachflow.builtins.event_log import EventLog, encode_event
from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, ComponentError
from reachflow.workcell.model import ComponentConfig, Workcell


def make_log(folder: Path, **options: Any) -> EventLog:
    workcell = Workcell(
        path=folder / "bench.yaml",
        name="bench",
        sensor=ComponentConfig("replay", {"positions": "s.csv"}, "sensor"),
        areas={},
    )
    context = ComponentContext(
        workcell=workcell, clock=SimulatedClock(), emit=lambda *a, **k: {}, yaml_path="outputs[0]"
    )
    return EventLog(options, context)


def strict_lines(path: Path) -> list[dict[str, Any]]:
    """Parse JSON Lines, refusing NaN/Infinity the way strict JSON readers do."""

    def refuse(name: str) -> None:
        raise AssertionError(f"non-standard JSON constant {name}")

    text = path.read_text(encoding="utf-8")
    assert text.endswith("\n")
    return [json.loads(line, parse_constant=refuse) for line in text.splitlines()]


def partial_files(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.partial"))


AREA = {"t": 1.5, "type": "area", "area": "N", "left": None, "left_t": None}
PREDICTION = {"t": 2.25, "type": "prediction", "origin": "N", "target": "QC1_in",
              "scores": {"QC1_in": 0.9, "QC2_in": 0.1}}
HAND = {"t": 2.3, "type": "hand", "position": [0.1, 0.2, 0.8], "confidence": 1.0}
SUMMARY = {"t": 9.0, "type": "summary", "reaches": 3, "predictions": 2, "stops": 1}


def test_events_are_written_in_order_one_compact_object_per_line(tmp_path: Path) -> None:
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    for event in (AREA, PREDICTION, SUMMARY):
        log.reachflow_event(event)
    log.reachflow_run_end(SUMMARY)
    log.close()
    lines = (tmp_path / "run.jsonl").read_text(encoding="utf-8").splitlines()
    assert lines[0] == '{"t":1.5,"type":"area","area":"N","left":null,"left_t":null}'
    assert strict_lines(tmp_path / "run.jsonl") == [AREA, PREDICTION, SUMMARY]


def test_hand_events_only_when_asked_for(tmp_path: Path) -> None:
    for hands, expected in ((False, [AREA]), (True, [AREA, HAND])):
        log = make_log(tmp_path, path=f"hands-{hands}.jsonl", hands=hands)
        log.open()
        log.reachflow_event(AREA)
        log.reachflow_event(HAND)
        log.close()
        assert strict_lines(tmp_path / f"hands-{hands}.jsonl") == expected


def test_log_appears_only_at_close_and_replaces_the_old_one_atomically(tmp_path: Path) -> None:
    target = tmp_path / "run.jsonl"
    target.write_text('{"old":true}\n', encoding="utf-8")
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.reachflow_event(AREA)
    log.reachflow_run_end(SUMMARY)
    # Until close the previous log is untouched and the new one is a .partial beside it.
    assert target.read_text(encoding="utf-8") == '{"old":true}\n'
    assert partial_files(tmp_path) == [log.partial_path]
    assert log.partial_path is not None
    assert log.partial_path.name.startswith("run.jsonl.")
    log.close()
    assert strict_lines(target) == [AREA]
    assert partial_files(tmp_path) == []


def test_run_end_makes_every_event_durable_in_the_partial_file(tmp_path: Path) -> None:
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.reachflow_event(AREA)
    log.reachflow_event(SUMMARY)
    log.reachflow_run_end(SUMMARY)
    assert log.partial_path is not None
    # Read through another handle, as someone recovering after a crash would.
    assert strict_lines(log.partial_path) == [AREA, SUMMARY]
    log.close()


def test_periodic_flush_leaves_data_in_the_partial_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(event_log, "FLUSH_INTERVAL_S", 0.0)
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.reachflow_event(AREA)
    assert log.partial_path is not None
    assert strict_lines(log.partial_path) == [AREA]  # no run_end, no close: a crash now
    log.close()


def test_without_a_flush_a_fast_run_stays_buffered(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The counterpart of the test above: flushing is periodic, not per event.
    monkeypatch.setattr(event_log, "FLUSH_INTERVAL_S", 3600.0)
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.reachflow_event(AREA)
    assert log.partial_path is not None
    assert log.partial_path.read_text(encoding="utf-8") == ""
    log.close()
    assert strict_lines(tmp_path / "run.jsonl") == [AREA]


def test_path_resolves_against_the_workcell_folder_and_folders_are_created(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    cell = tmp_path / "cell"
    cell.mkdir()
    log = make_log(cell, path="out/today/run.jsonl")
    log.open()
    log.reachflow_event(AREA)
    log.close()
    assert strict_lines(cell / "out" / "today" / "run.jsonl") == [AREA]
    assert not (tmp_path / "out").exists()


def test_finished_log_is_readable_by_others(tmp_path: Path) -> None:
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.reachflow_event(AREA)
    log.close()
    assert (tmp_path / "run.jsonl").stat().st_mode & 0o044 == 0o044


def test_a_folder_as_path_is_a_one_line_error(tmp_path: Path) -> None:
    (tmp_path / "logs").mkdir()
    log = make_log(tmp_path, path="logs")
    with pytest.raises(ComponentError, match=r"is a folder; give a file name"):
        log.open()
    log.close()  # safe after a failed open


def test_close_twice_and_close_without_open_are_harmless(tmp_path: Path) -> None:
    make_log(tmp_path, path="never.jsonl").close()
    assert not (tmp_path / "never.jsonl").exists()
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.reachflow_event(AREA)
    log.close()
    log.close()
    assert strict_lines(tmp_path / "run.jsonl") == [AREA]


def test_a_run_that_never_started_keeps_the_previous_log(tmp_path: Path) -> None:
    # Opened, then another component failed to open: no event was ever written.
    target = tmp_path / "run.jsonl"
    target.write_text('{"previous":true}\n', encoding="utf-8")
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.close()
    assert target.read_text(encoding="utf-8") == '{"previous":true}\n'
    assert partial_files(tmp_path) == []


def test_a_run_that_failed_midway_still_leaves_its_log(tmp_path: Path) -> None:
    # An error after some events: no summary, no run_end, but close() still runs.
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.reachflow_event(AREA)
    log.reachflow_event(PREDICTION)
    log.close()
    assert strict_lines(tmp_path / "run.jsonl") == [AREA, PREDICTION]


def test_event_after_close_is_an_error_not_silently_lost(tmp_path: Path) -> None:
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.close()
    with pytest.raises(ComponentError, match="while not open"):
        log.reachflow_event(AREA)


def test_hooks_are_called_through_pluggy_like_any_plugin(tmp_path: Path) -> None:
    pm = pluggy.PluginManager(PROJECT_NAME)
    pm.add_hookspecs(hookspecs)
    log = make_log(tmp_path, path="run.jsonl", hands=True)
    log.open()
    pm.register(log, name="outputs[0]")
    pm.check_pending()
    pm.hook.reachflow_event(event=HAND)
    pm.hook.reachflow_event(event=SUMMARY)
    pm.hook.reachflow_run_end(summary=SUMMARY)
    log.close()
    assert strict_lines(tmp_path / "run.jsonl") == [HAND, SUMMARY]


# --------------------------------------------------------------------------- encoding


def test_floats_stay_numbers_and_numpy_values_become_plain_json() -> None:
    event = {
        "t": np.float64(0.1),
        "type": "hand",
        "position": np.array([0.25, -0.5, 1.0]),
        "confidence": np.float32(0.5),
        "count": np.int64(3),
        "ok": np.bool_(True),
    }
    assert encode_event(event) == (
        '{"t":0.1,"type":"hand","position":[0.25,-0.5,1.0],"confidence":0.5,'
        '"count":3,"ok":true}'
    )


def test_nan_and_infinity_become_null() -> None:
    event = {"t": 1.0, "type": "prediction", "origin": "N", "target": None,
             "scores": {"A": float("nan"), "B": np.float32("inf")},
             "trail": [1.0, float("-inf")], "arr": np.array([np.nan, 2.0])}
    decoded = json.loads(encode_event(event))
    assert decoded["scores"] == {"A": None, "B": None}
    assert decoded["trail"] == [1.0, None]
    assert decoded["arr"] == [None, 2.0]


def test_non_ascii_area_names_are_written_as_utf8(tmp_path: Path) -> None:
    log = make_log(tmp_path, path="run.jsonl")
    log.open()
    log.reachflow_event({"t": 0.0, "type": "area", "area": "Bancada_ç"})
    log.close()
    assert "Bancada_ç" in (tmp_path / "run.jsonl").read_text(encoding="utf-8")


def test_unserialisable_value_is_a_one_line_error() -> None:
    with pytest.raises(ComponentError, match=r"event 'robot' at t=1.0 cannot be written"):
        encode_event({"t": 1.0, "type": "robot", "state": object()})


@pytest.mark.parametrize(
    ("options", "valid"),
    [
        ({"path": "run.jsonl"}, True),
        ({"path": "run.jsonl", "hands": True}, True),
        ({}, False),
        ({"path": ""}, False),
        ({"path": "run.jsonl", "hands": "yes"}, False),
    ],
)
def test_options_schema(options: dict[str, Any], valid: bool) -> None:
    validator = jsonschema.Draft202012Validator(EventLog.options_schema)
    assert validator.is_valid(options) is valid
