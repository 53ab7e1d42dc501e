"""The output's lifecycle on hand-fed events: when it writes, what it never leaves
half-written, and what it does after an error."""

from __future__ import annotations

import contextlib
import errno
import logging
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import matplotlib.image
import pytest
import reachflow_plot.output as output_module
from plot_testing import plot_output

from reachflow.components import ComponentError

EVENTS = [
    {"t": 0.0, "type": "robot", "state": "moving", "target": "q1", "reason": "cycle"},
    {"t": 0.0, "type": "area", "area": "N", "left": None, "left_t": None},
    {"t": 1.5, "type": "area", "area": None, "left": "N", "left_t": 1.46},
    {"t": 1.6, "type": "prediction", "origin": "N", "target": "Q1", "scores": {"Q1": 1.0}},
    {"t": 1.62, "type": "robot", "state": "stopping", "target": "q1", "reason": "predicted"},
    {"t": 1.9, "type": "robot", "state": "paused", "target": "q1", "reason": "predicted"},
    {"t": 2.0, "type": "area", "area": "Q1", "left": None, "left_t": None},
    {"t": 2.0, "type": "prediction", "origin": "N", "target": None, "scores": {}},
    {"t": 2.4, "type": "contact", "distance_m": 0.05, "link": "wrist_3"},
]
SUMMARY = {"t": 4.0, "type": "summary", "reaches": 1, "predictions": 1, "stops": 1}


def feed(output: Any, events: list[dict]) -> None:
    for event in events:
        output.reachflow_event(event)


def test_the_plot_is_written_at_close_after_run_end_and_only_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    output = plot_output(tmp_path, dpi=40)
    output.open()
    feed(output, [*EVENTS, SUMMARY])
    output.reachflow_run_end(SUMMARY)
    assert not (tmp_path / "plot.png").exists()  # other outputs' run_end comes first
    output.close()
    assert output.pages_written == [tmp_path / "plot.png"]
    # 3 areas, one panel: 4.18 in x 14 in (see test_plot_run) at 40 dpi.
    assert matplotlib.image.imread(tmp_path / "plot.png").shape[:2] == (167, 560)
    calls: list[object] = []
    monkeypatch.setattr(output, "draw", lambda: calls.append(1))
    output.close()
    assert calls == []


def test_close_without_run_end_draws_what_it_has(tmp_path: Path) -> None:
    output = plot_output(tmp_path, dpi=40)
    output.open()
    feed(output, EVENTS)
    output.close()  # the run stopped by an error: no summary, no run_end
    assert output.timeline.summary is None
    assert output.pages_written == [tmp_path / "plot.png"]
    assert matplotlib.image.imread(tmp_path / "plot.png").shape[:2] == (167, 560)


def test_a_run_without_events_leaves_the_previous_plot_alone(tmp_path: Path) -> None:
    (tmp_path / "plot.png").write_bytes(b"the previous run's plot")
    output = plot_output(tmp_path)
    output.open()
    output.close()
    assert (tmp_path / "plot.png").read_bytes() == b"the previous run's plot"
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix != ".yaml") == ["plot.png"]


@contextlib.contextmanager
def _disk_full_halfway(path: Path, **options: Any) -> Iterator[Any]:
    """The real atomic write, but the disk fills up half-way through the PNG."""
    with REAL_ATOMIC_WRITE(path, **options) as stream:

        class HalfWriter:
            def write(self, data: bytes) -> int:
                stream.write(data[: len(data) // 2])
                raise OSError(errno.ENOSPC, "No space left on device")

        yield HalfWriter()


REAL_ATOMIC_WRITE = output_module.atomic_write


def test_a_failed_write_never_leaves_half_a_png(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "plot.png").write_bytes(b"the previous run's plot")
    output = plot_output(tmp_path)
    output.open()
    feed(output, [*EVENTS, SUMMARY])
    monkeypatch.setattr(output_module, "atomic_write", _disk_full_halfway)
    output.reachflow_run_end(SUMMARY)
    with pytest.raises(ComponentError, match=r"cannot write the timeline plot .*plot\.png: No "):
        output.close()
    assert (tmp_path / "plot.png").read_bytes() == b"the previous run's plot"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_after_an_error_a_failed_drawing_is_logged_not_raised(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    output = plot_output(tmp_path)
    output.open()
    feed(output, EVENTS)
    monkeypatch.setattr(output_module, "atomic_write", _disk_full_halfway)
    with caplog.at_level(logging.WARNING, logger="reachflow_plot.output"):
        output.close()  # must not replace the error that stopped the run
    assert "plot.png not written" in caplog.text and "No space left" in caplog.text
    assert not (tmp_path / "plot.png").exists()


def test_open_refuses_a_folder_and_creates_missing_folders(tmp_path: Path) -> None:
    (tmp_path / "taken.png").mkdir()
    with pytest.raises(ComponentError, match=r"is a folder; give a \.png file name"):
        plot_output(tmp_path, path="taken.png").open()
    plot_output(tmp_path, path="deep/er/plot.png").open()
    assert (tmp_path / "deep" / "er").is_dir()


def test_open_checks_the_window(tmp_path: Path) -> None:
    with pytest.raises(ComponentError, match="ends before it starts"):
        plot_output(tmp_path, window=[3, 1]).open()


def test_importing_the_plugin_does_not_import_matplotlib() -> None:
    code = "import sys, reachflow_plot; print('matplotlib' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


def test_a_width_far_too_small_gets_an_overview_and_only_the_busy_panels(
    tmp_path: Path,
) -> None:
    output = plot_output(tmp_path, width_s=0.5, dpi=40)
    output.open()
    long_run = {**SUMMARY, "t": 1000.0}  # 1000 s in 0.5 s panels: 2000 panels
    feed(output, [*EVENTS, long_run])
    output.reachflow_run_end(long_run)
    output.close()
    # Page 1: the whole run in one panel; page 2: the three 0.5 s panels where something
    # changed (0-0.5, 1.5-2, 2-2.5); the 1997 others are left out.
    assert output.pages_written == [tmp_path / "plot.png", tmp_path / "plot-2.png"]
    overview = matplotlib.image.imread(tmp_path / "plot.png")
    busy = matplotlib.image.imread(tmp_path / "plot-2.png")
    assert overview.shape[:2] == (167, 560)
    assert busy.shape[0] > 2 * overview.shape[0]


def test_speed_events_are_kept_and_drawn_as_a_step_line(tmp_path: Path) -> None:
    speeds = [
        {"t": 0.5, "type": "speed", "scale": 0.4, "reason": "separation 0.70 m: speed 40 %"},
        {"t": 3.0, "type": "speed", "scale": 1.0, "reason": "separation 1.60 m: clear"},
    ]
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    with_speed = plot_output(tmp_path / "a", dpi=40)
    plain = plot_output(tmp_path / "b", dpi=40)
    for output, events in ((with_speed, [*EVENTS, *speeds]), (plain, EVENTS)):
        output.open()
        feed(output, sorted([*events, SUMMARY], key=lambda e: e["t"]))
        output.reachflow_run_end(SUMMARY)
        output.close()
    assert with_speed.timeline.speeds == [(0.5, 0.4), (3.0, 1.0)]
    a = matplotlib.image.imread(tmp_path / "a" / "plot.png")
    b = matplotlib.image.imread(tmp_path / "b" / "plot.png")
    assert a.shape == b.shape and (a != b).any()  # the line is on the page
