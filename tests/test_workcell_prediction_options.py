"""prediction.options are checked against the chosen method's Settings, with each error on
its own line, as any component's options are."""

from __future__ import annotations

from pathlib import Path

from reachflow.host import load_host
from reachflow.workcell import validate_file

WORKCELL = """\
reachflow: 1
sensor: {type: simulated-operator}
areas:
  N: {center: [0.3, 0.0, 0.8], radius: 0.08, height: 0.1}
prediction:
  method: fused
  options:
    margin: 1.5
    heading_wieght: 2.0
"""


def test_each_bad_option_is_located_with_its_fix(tmp_path: Path):
    path = tmp_path / "wc.yaml"
    path.write_text(WORKCELL)
    lines = [d.format() for d in validate_file(path, load_host())]
    assert any(
        line.startswith(f"{path}:8:13: prediction.options.margin:")
        and ">= 0.5 and <= 1.0" in line
        for line in lines
    ), lines
    assert any(
        line.startswith(f"{path}:9:5: prediction.options.heading_wieght:")
        and "did you mean 'heading_weight'" in line
        for line in lines
    ), lines


def test_options_that_disagree_with_each_other_are_reported_on_the_block(tmp_path: Path):
    path = tmp_path / "wc.yaml"
    path.write_text(WORKCELL.replace("margin: 1.5", "margin: 0.7").replace(
        "heading_wieght: 2.0", "release: 0.8"))
    [diagnostic] = validate_file(path, load_host())
    assert diagnostic.key_path == "prediction.options" and diagnostic.line == 8
    assert "must not exceed margin" in diagnostic.message


def test_thesis_options_are_those_of_the_thesis_method(tmp_path: Path):
    path = tmp_path / "wc.yaml"
    path.write_text(WORKCELL.replace("method: fused", "method: thesis").replace(
        "margin: 1.5", "delta: 0.4").replace("heading_wieght: 2.0", "components: 3"))
    assert validate_file(path, load_host()) == []
