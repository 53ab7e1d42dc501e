"""Lost hand data and the pauses it causes are drawn apart from everything else; a long
gap in the data gets an overview, not a refusal."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.image
import numpy as np
from plot_testing import has_colour, plot_output
from reachflow_plot.render import (
    HAND_LOST_COLOUR,
    STATE_COLOURS,
    header_height_in,
)
from reachflow_plot.timeline import PERCEPTION_PAUSED

from reachflow.cli import main
from reachflow.testing import write_bench_workcell

DPI = 40


def pixels_of(image, hex_colour: str) -> int:
    """Pixels of exactly this colour: a drawn band, not the antialiased edge of a line."""
    target = np.array([int(hex_colour[i : i + 2], 16) / 255 for i in (1, 3, 5)])
    return int((np.abs(image[..., :3] - target) <= 1.5 / 255).all(axis=-1).sum())


def _hand(t: float, lost: bool) -> dict:
    return {"t": t, "type": "hand", "position": None if lost else [0.3, 0.0, 0.8],
            "confidence": 0.0 if lost else 1.0}


def _panels(tmp_path: Path, events: list[dict]):
    output = plot_output(tmp_path, dpi=DPI)
    output.open()
    for event in events:
        output.reachflow_event(event)
    output.close()
    image = matplotlib.image.imread(tmp_path / "plot.png")
    return image[round(header_height_in(3) * DPI) :]  # below the legend: the panel only


def test_lost_hand_periods_and_perception_pauses_have_their_own_look(tmp_path: Path):
    events = [
        {"t": 0.0, "type": "robot", "state": "moving", "target": "q1", "reason": "cycle"},
        *(_hand(i / 10, lost=10 <= i < 25) for i in range(40)),
        {"t": 1.5, "type": "robot", "state": "paused", "target": "q1",
         "reason": "perception lost: no hand data for 0.5 s"},
        {"t": 2.6, "type": "robot", "state": "moving", "target": "q1", "reason": "resumed"},
        {"t": 3.0, "type": "robot", "state": "paused", "target": "q1", "reason": "predicted"},
        {"t": 4.0, "type": "summary", "reaches": 0},
    ]
    panel = _panels(tmp_path, events)
    assert pixels_of(panel, HAND_LOST_COLOUR) > 1000
    assert pixels_of(panel, STATE_COLOURS[PERCEPTION_PAUSED]) > 100
    assert has_colour(panel, STATE_COLOURS["paused"])  # the prediction's pause: still red
    assert STATE_COLOURS[PERCEPTION_PAUSED] != STATE_COLOURS["paused"]


def test_without_lost_data_neither_is_drawn(tmp_path: Path):
    events = [
        {"t": 0.0, "type": "robot", "state": "moving", "target": "q1", "reason": "cycle"},
        *(_hand(i / 10, lost=False) for i in range(40)),
        {"t": 3.0, "type": "robot", "state": "paused", "target": "q1", "reason": "predicted"},
        {"t": 4.0, "type": "summary", "reaches": 0},
    ]
    panel = _panels(tmp_path, events)
    assert pixels_of(panel, HAND_LOST_COLOUR) < 100  # antialiased grid lines at most
    assert pixels_of(panel, STATE_COLOURS[PERCEPTION_PAUSED]) == 0


def test_a_100000_s_gap_is_plotted_with_an_overview_and_the_summary_printed(
    tmp_path: Path, capsys
):
    bench = write_bench_workcell(tmp_path)
    csv = tmp_path / "session.csv"
    assert main(["simulate", str(bench), "--out", str(csv), "--reaches", "14"]) == 0
    lines = csv.read_text().splitlines()
    half = len(lines) // 2
    shifted = []
    for line in lines[half:]:
        t, rest = line.split(",", 1)
        shifted.append(f"{float(t) + 100_000:.6f},{rest}")
    csv.write_text("\n".join([*lines[:half], *shifted]) + "\n")
    replay = write_bench_workcell(
        tmp_path,
        sensor=f"sensor: {{type: replay, positions: {csv.name}}}",
        outputs="  - {type: timeline-plot, path: plot.png, width_s: 60}\n",
        name="gap.yaml",
    )
    capsys.readouterr()
    assert main(["run", str(replay), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["duration_s"] > 100_000
    overview = matplotlib.image.imread(tmp_path / "plot.png")
    assert (tmp_path / "plot-2.png").is_file()
    assert not (tmp_path / "plot-3.png").exists()  # a handful of busy panels, one page
    # The long pause for lost hand data fills the overview in purple.
    assert has_colour(overview, STATE_COLOURS[PERCEPTION_PAUSED])
