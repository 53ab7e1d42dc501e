"""A short replay saved as .rrd and read back with Rerun's own reader: what the view
shows must be what the event log says, sample by sample and event by event."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest
from reachflow_rerun.scene import HAND_RGB
from rerun_testing import bench_with_rerun, read_events, read_session, timed

from reachflow.host import load_host
from reachflow.run import Run
from reachflow.workcell import load_workcell

F32 = 1e-6  # positions go through float32


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict, list]:
    folder = tmp_path_factory.mktemp("session")
    host = load_host()
    workcell = load_workcell(bench_with_rerun(folder), host)
    Run(workcell, host).execute()
    return folder, read_session(folder / "session.rrd"), read_events(folder / "run.jsonl")


def test_every_valid_hand_sample_is_a_point_at_its_time(saved) -> None:
    _, session, events = saved
    valid = [e for e in events if e["type"] == "hand" and e["position"] is not None]
    rows = timed(session, "/hand/raw")
    assert len(rows) == len(valid) > 300
    for row, event in zip(rows, valid, strict=True):
        assert row["t"] == pytest.approx(event["t"], abs=1e-9)
        assert row["Points3D:positions"] == [pytest.approx(event["position"], abs=F32)]


def test_lost_hand_data_is_a_step_series(saved) -> None:
    _, session, events = saved
    hands = [e for e in events if e["type"] == "hand"]
    changes, last = [], None
    for e in hands:
        lost = e["position"] is None
        if lost != last:
            changes.append((e["t"], 1.0 if lost else 0.0))
            last = lost
    assert any(v == 1.0 for _, v in changes)  # the bench's operator loses the hand
    rows = [(r["t"], r["Scalars:scalars"][0]) for r in session["/hand/lost"]]
    assert rows == [pytest.approx(c, abs=1e-9) for c in changes]


def test_areas_are_static_cylinders_coloured_by_criticality(saved) -> None:
    folder, session, _ = saved
    areas = load_workcell(folder / "bench.yaml", load_host()).areas
    colours = {}
    for name, area in areas.items():
        (row,) = session[f"/areas/{name}"]
        assert "t" not in row  # static: there at every time
        assert row["Cylinders3D:centers"] == [pytest.approx(area.center, abs=F32)]
        assert row["Cylinders3D:radii"] == [pytest.approx(area.radius, abs=F32)]
        assert row["Cylinders3D:lengths"] == [pytest.approx(2 * area.height, abs=F32)]
        colours[name] = row["Cylinders3D:colors"][0] >> 8  # RGBA packed: drop alpha
    assert colours["Q1"] == colours["Q2"] != colours["N"]
    assert not areas["N"].critical and areas["Q1"].critical


def test_scores_are_series_that_follow_every_prediction(saved) -> None:
    _, session, events = saved
    predictions = [e for e in events if e["type"] == "prediction"]
    assert predictions and any(e["target"] is None for e in predictions)
    for name in ("N", "Q1", "Q2"):
        rows = session[f"/scores/{name}"]
        assert len(rows) == len(predictions)
        for row, event in zip(rows, predictions, strict=True):
            assert row["t"] == pytest.approx(event["t"], abs=1e-9)
            expected = event["scores"].get(name, 0.0)
            assert row["Scalars:scalars"] == [pytest.approx(expected, abs=1e-9)]


def test_the_named_target_is_highlighted_and_cleared_when_withdrawn(saved) -> None:
    folder, session, events = saved
    areas = load_workcell(folder / "bench.yaml", load_host()).areas
    rows = session["/prediction/target"]
    predictions = [e for e in events if e["type"] == "prediction"]
    assert len(rows) == len(predictions)
    for row, event in zip(rows, predictions, strict=True):
        if event["target"] is None:
            assert "Clear:is_recursive" in row and "Cylinders3D:centers" not in row
        else:
            centre = areas[event["target"]].center
            assert row["Cylinders3D:centers"] == [pytest.approx(centre, abs=F32)]
            assert row["Cylinders3D:labels"][0].startswith(f"predicted: {event['target']}")


def test_robot_states_are_text_and_holds_mark_the_area(saved) -> None:
    folder, session, events = saved
    workcell = load_workcell(folder / "bench.yaml", load_host())
    robot = [e for e in events if e["type"] == "robot"]
    texts = [r["TextLog:text"][0] for r in session["/robot/state"]]
    assert len(texts) == len(robot)
    for text, event in zip(texts, robot, strict=True):
        assert text.startswith(event["state"]) and text.endswith(event["reason"])
    held = [e for e in robot if e["state"] == "paused" and e["target"] in workcell.critical_map]
    assert held
    markers = {round(r["t"], 6): r for r in session["/robot/hold"] if "Points3D:positions" in r}
    for event in held:
        area = workcell.areas[workcell.critical_map[event["target"]]]
        marker = markers[round(event["t"], 6)]
        x, y, z = marker["Points3D:positions"][0]
        assert (x, y) == pytest.approx(area.center[:2], abs=F32)
        assert z > area.center[2] + area.height  # above the area it keeps the robot out of
        assert event["reason"] in marker["Points3D:labels"][0]


def test_the_session_is_renamed_into_place_and_the_same_every_run(saved, tmp_path) -> None:
    folder, session, _ = saved
    assert not (folder / "session.rrd.partial").exists()
    host = load_host()
    Run(load_workcell(bench_with_rerun(tmp_path), host), host).execute()
    again = read_session(tmp_path / "session.rrd")
    assert again == session  # the run's clock only: no wall-clock timeline in the file


def test_the_trail_is_the_last_two_seconds_fading_into_the_past(saved) -> None:
    _, session, events = saved
    valid = [(e["t"], e["position"]) for e in events if e["type"] == "hand" and e["position"]]
    rows = session["/hand/trail"]
    assert len(rows) > 100
    gaps = [b["t"] - a["t"] for a, b in itertools.pairwise(rows)]
    assert min(gaps) >= 0.1 - 1e-9  # redrawn at trail_hz (10) of the run's clock
    for row in rows[::10]:
        expected = [p for t, p in valid if row["t"] - 2.0 <= t <= row["t"]]
        assert row["Points3D:positions"] == [pytest.approx(p, abs=F32) for p in expected]
        reds = [(colour >> 24) & 0xFF for colour in row["Points3D:colors"]]
        blues = [(colour >> 8) & 0xFF for colour in row["Points3D:colors"]]
        assert (reds[-1], blues[-1]) == (HAND_RGB[0], HAND_RGB[2])  # the newest: the hand's
        assert blues == sorted(blues, reverse=True)  # older ones fade to the background
        radii = row["Points3D:radii"]
        assert radii == sorted(radii)  # and shrink


def test_the_file_carries_the_default_layout(saved) -> None:
    import rerun as rr

    folder, _, _ = saved
    reader = rr.chunk.RrdReader(folder / "session.rrd")
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
