"""docs/architecture.md shows what the code does: its picture and its console listing are
the output of ``reachflow graph``, and a hand sample's path takes at most eight steps."""

from __future__ import annotations

import re
import sys
from pathlib import Path

from reachflow.cli import main

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
sys.path.insert(0, str(ROOT / "tools"))

import render_run_graph  # noqa: E402


def test_the_pictures_dot_source_is_what_reachflow_graph_prints_now():
    committed = render_run_graph.DOT.read_text(encoding="utf-8")
    assert committed == render_run_graph.graph_dot(), (
        "the run graph changed: run `.venv/bin/python tools/render_run_graph.py`"
    )
    assert render_run_graph.PNG.stat().st_size > 10_000
    assert "images/run-graph.png" in DOC


def test_the_console_listing_is_what_reachflow_graph_prints(capsys):
    block = re.search(r"```console\n\$ reachflow graph workcells/demo.yaml\n(.*?)```", DOC, re.S)
    assert block is not None
    assert main(["graph", str(ROOT / "workcells" / "demo.yaml")]) == 0
    assert capsys.readouterr().out == block.group(1)


def test_a_hand_sample_reaches_the_robot_in_at_most_eight_named_steps():
    section = DOC.split("## The path of one hand sample", 1)[1].split("\n## ", 1)[0]
    steps = re.findall(r"^(\d+)\. \*\*([^*]+)\*\*", section, re.M)
    assert 1 <= len(steps) <= 8
    assert [int(n) for n, _ in steps] == list(range(1, len(steps) + 1))
    assert steps[0][1] == "sensor" and steps[-1][1] == "robot supervisor"
    graph_doc = (ROOT / "reachflow" / "graph.py").read_text(encoding="utf-8")
    for _, name in steps:
        assert f"**{name}**" in graph_doc  # the module says the same
