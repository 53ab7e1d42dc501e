"""End to end: a workcell with ``timeline-plot`` outputs run through reachflow's Run.

The bench (3 areas, simulated operator, kinematic robot, cycle task) runs about 31 s of
replayed time and pauses the robot at least once, so the plot has every track to draw.

Expected pixel sizes, from the layout documented in ``reachflow_plot.render`` (inches):
the figure is 14 wide. With 3 areas the header is title 0.4 + summary 0.3 + legend
(one row of areas, one row of robot marks) 2 x 0.25 + pad 0.15 = 1.35; a panel is
(3 + 3 area rows + 2 robot rows) x 0.26 + 2 track gaps x 0.1 + time axis 0.45 = 2.73;
panels are 0.2 apart; 0.1 below. One panel: 1.35 + 2.73 + 0.1 = 4.18 in.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib.image
import pytest
from plot_testing import has_colour, write_workcell

from reachflow import hookimpl
from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.workcell import load_workcell

ONE_PANEL_IN = 4.18
PANEL_STEP_IN = 2.73 + 0.2
Q1_COLOUR = "#9467bd"  # the second area's colour
PAUSED_COLOUR = "#e53935"
MOVING_COLOUR = "#43a047"
CRITICAL_ROW_COLOUR = "#fde4e4"
INCOMPLETE_COLOUR = "#c62828"


def run(folder: Path, outputs: str, host: Any = None, events: bool = True) -> dict:
    path = write_workcell(folder, outputs)
    host = host or load_host()
    logs = [folder / "events.jsonl"] if events else []
    return Run(load_workcell(path, host), host, RunOptions(event_logs=logs)).execute()


@pytest.fixture(scope="module")
def bench_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """One run, four plots of it: whole run; 10 s panels at dpi 50; 10 s panels two to a
    page (a stale fourth page from an earlier run lying beside it); a 5 s window."""
    folder = tmp_path_factory.mktemp("bench")
    (folder / "out").mkdir()
    (folder / "out" / "paged-4.png").write_bytes(b"an earlier, longer run")
    summary = run(folder, (
        "  - {type: timeline-plot, path: out/whole.png}\n"
        "  - {type: timeline-plot, path: out/panels.png, width_s: 10, dpi: 50}\n"
        "  - {type: timeline-plot, path: out/paged.png, width_s: 10, panels_per_page: 2}\n"
        "  - {type: timeline-plot, path: out/window.png, window: [5, 10], title: five s}\n"
    ))
    return folder, summary


def pixels(inches: float, dpi: int) -> int:
    return round(inches * dpi)


def test_the_whole_run_is_one_readable_png(bench_run: tuple[Path, dict]) -> None:
    folder, summary = bench_run
    assert summary["stops"] >= 1 and summary["duration_s"] > 20
    image = matplotlib.image.imread(folder / "out" / "whole.png")
    assert image.shape[:2] == (pixels(ONE_PANEL_IN, 100), 1400)
    # Drawn, not blank: the robot moved and was paused; Q1 was entered (its colour), and
    # the critical rows are shaded.
    for colour in (Q1_COLOUR, PAUSED_COLOUR, MOVING_COLOUR, CRITICAL_ROW_COLOUR):
        assert has_colour(image, colour), colour
    assert not has_colour(image, INCOMPLETE_COLOUR)  # a whole run: no red warning header


def test_panels_stack_on_a_page_and_follow_the_dpi(bench_run: tuple[Path, dict]) -> None:
    folder, summary = bench_run
    panels = int(-(-summary["t"] // 10))  # about 31 s in 10 s panels
    assert 3 <= panels <= 4
    image = matplotlib.image.imread(folder / "out" / "panels.png")
    height_in = ONE_PANEL_IN + (panels - 1) * PANEL_STEP_IN  # 12.97 in for 4
    assert image.shape[:2] == (pixels(height_in, 50), 700)


def test_more_panels_than_a_page_holds_go_to_further_pages(
    bench_run: tuple[Path, dict],
) -> None:
    folder, summary = bench_run
    panels = int(-(-summary["t"] // 10))
    assert 3 <= panels <= 4  # two pages of two panels at most
    first = matplotlib.image.imread(folder / "out" / "paged.png")
    second = matplotlib.image.imread(folder / "out" / "paged-2.png")
    assert first.shape[:2] == (pixels(ONE_PANEL_IN + PANEL_STEP_IN, 100), 1400)
    on_second = panels - 2
    second_in = ONE_PANEL_IN + (on_second - 1) * PANEL_STEP_IN
    assert second.shape[:2] == (pixels(second_in, 100), 1400)
    assert not (folder / "out" / "paged-3.png").exists()
    # An earlier run's page 4 is not this run's: it is removed only if it follows on from
    # this run's pages (page 3 does not exist), so it stays.
    assert (folder / "out" / "paged-4.png").read_bytes() == b"an earlier, longer run"


def test_a_window_plots_one_panel_of_that_part(bench_run: tuple[Path, dict]) -> None:
    folder, _ = bench_run
    image = matplotlib.image.imread(folder / "out" / "window.png")
    assert image.shape[:2] == (pixels(ONE_PANEL_IN, 100), 1400)


def test_nothing_but_the_pngs_and_the_log_is_left_in_the_folder(
    bench_run: tuple[Path, dict],
) -> None:
    folder, _ = bench_run
    assert sorted(p.name for p in (folder / "out").iterdir()) == [
        "paged-2.png", "paged-4.png", "paged.png", "panels.png", "whole.png", "window.png"
    ]


def test_stale_pages_right_after_the_last_are_removed(tmp_path: Path) -> None:
    (tmp_path / "paged-2.png").write_bytes(b"old page 2")
    (tmp_path / "paged-3.png").write_bytes(b"old page 3")
    run(tmp_path, "  - {type: timeline-plot, path: paged.png, width_s: 40}\n", events=False)
    assert matplotlib.image.imread(tmp_path / "paged.png").shape[:2] == (418, 1400)
    assert not (tmp_path / "paged-2.png").exists()
    assert not (tmp_path / "paged-3.png").exists()


class FailsMidRun:
    """A subscriber that breaks the run at the first reach after t = 10 s."""

    @hookimpl
    def reachflow_event(self, event: dict) -> None:
        if event["type"] == "motion" and event["t"] > 10:
            raise RuntimeError("subscriber broke")


def test_a_run_stopped_by_an_error_still_gets_its_plot(tmp_path: Path) -> None:
    host = load_host()
    with pytest.raises(RuntimeError, match="subscriber broke"), host.attached(
        FailsMidRun(), "fails-mid-run"
    ):
        run(tmp_path, "  - {type: timeline-plot, path: broken.png}\n", host=host)
    events = [json.loads(line) for line in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert events[-1]["type"] == "summary"  # finishing after an error still sums up
    assert events[-1]["ended_by"] == "error"
    assert "subscriber broke" in events[-1]["error"]
    image = matplotlib.image.imread(tmp_path / "broken.png")
    assert image.shape[:2] == (418, 1400)
    assert has_colour(image, INCOMPLETE_COLOUR)  # the red INCOMPLETE header
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix == ".png") == ["broken.png"]
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
