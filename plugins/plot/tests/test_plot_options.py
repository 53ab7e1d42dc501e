"""Options: defaults, the window check, page names, located errors from ``validate``."""

from __future__ import annotations

from pathlib import Path

import pytest
from plot_testing import plot_output, write_workcell
from reachflow_plot.options import PlotSettings, page_path

from reachflow.host import load_host
from reachflow.settings import SettingsError
from reachflow.workcell import validate_file


def test_defaults_title_from_the_workcell_and_path_beside_it(tmp_path: Path) -> None:
    plot = plot_output(tmp_path, path="plots/run.png")
    assert plot.path == tmp_path / "plots" / "run.png"
    assert plot.title == "bench"
    settings = plot.settings
    assert (settings.dpi, settings.width_s, settings.window) == (100, None, None)
    assert settings.panels_per_page == 6


def test_given_options_are_kept(tmp_path: Path) -> None:
    plot = plot_output(tmp_path, path="/abs/run.png", title="Test 3", dpi=72, width_s=30,
                       window=[5, 65], panels_per_page=2)
    settings = plot.settings
    assert plot.path == Path("/abs/run.png") and plot.title == "Test 3"
    assert (settings.dpi, settings.width_s) == (72, 30.0)
    assert settings.window == (5.0, 65.0)
    assert settings.panels_per_page == 2


def test_a_window_must_start_before_it_ends() -> None:
    reversed_window = r"window \[9, 3\] ends before it starts.*e\.g\. \[3\.0, 9\.0\]"
    with pytest.raises(SettingsError, match=reversed_window):
        PlotSettings.from_options({"path": "a.png", "window": [9, 3]})
    with pytest.raises(SettingsError, match="ends before it starts"):
        PlotSettings.from_options({"path": "a.png", "window": [4, 4]})


def test_extra_pages_are_named_after_the_first(tmp_path: Path) -> None:
    first = plot_output(tmp_path, path="out/run.PNG").path
    assert page_path(first, 1) == tmp_path / "out" / "run.PNG"
    assert page_path(first, 3) == tmp_path / "out" / "run-3.PNG"


def test_validate_accepts_every_option(tmp_path: Path) -> None:
    path = write_workcell(tmp_path, "  - type: timeline-plot\n    path: out/run.png\n"
                          "    width_s: 20\n    window: [0, 60]\n    panels_per_page: 3\n"
                          "    title: QC test\n    dpi: 120\n")
    assert validate_file(path, load_host()) == []


def test_validate_locates_bad_options(tmp_path: Path) -> None:
    # The bench workcell has 20 lines; `outputs:` is line 21, the list item line 22.
    path = write_workcell(tmp_path, "  - type: timeline-plot\n    path: out/run.jpg\n"
                          "    dpi: 10\n    widht_s: 5\n    window: [3]\n")
    messages = [d.format() for d in validate_file(path, load_host())]
    assert len(messages) == 4, messages
    by_key = {m.split(": ")[1]: m for m in messages}
    assert by_key["outputs[0].path"].startswith(f"{path}:23:11:")
    assert ".png" in by_key["outputs[0].path"]
    assert by_key["outputs[0].dpi"].startswith(f"{path}:24:10:")
    assert "did you mean 'width_s'" in by_key["outputs[0].widht_s"]
    assert "2" in by_key["outputs[0].window"]


def test_validate_requires_a_path(tmp_path: Path) -> None:
    path = write_workcell(tmp_path, "  - {type: timeline-plot, width_s: 10}\n")
    messages = [d.format() for d in validate_file(path, load_host())]
    assert len(messages) == 1 and "path" in messages[0]
