"""The options tables of docs/ and plugins/*/README.md are what the declarations generate.

Each table of a component's options sits between ``<!-- options: KIND TYPE [OPTION] -->``
and ``<!-- /options -->`` and must equal :func:`reachflow.settings_docs.options_table` of
that type's ``Settings``; ``tools/options_tables.py`` rewrites them after a change. A
table that lists options with their defaults outside such markers would be a second,
unchecked declaration, so that fails too.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from reachflow.host import load_host
from reachflow.settings_docs import MARKER, doc_files, render_tables

ROOT = Path(__file__).resolve().parents[1]
HOST = load_host()
FILES = doc_files(ROOT)
OPTIONS_HEADER = re.compile(r"^\| (`[^`]+` )?option \|.*\bdefault\b", re.MULTILINE)


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_marked_table_is_generated(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert render_tables(text, HOST) == text, (
        f"{path.relative_to(ROOT)}: an options table differs from its declaration; "
        "run .venv/bin/python tools/options_tables.py"
    )


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_options_table_is_written_by_hand(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    marked = [m.span("table") for m in MARKER.finditer(text)]
    for header in OPTIONS_HEADER.finditer(text):
        line = text.count("\n", 0, header.start()) + 1
        inside = any(start <= header.start() < end for start, end in marked)
        assert inside, f"{path.relative_to(ROOT)}:{line}: an options table outside the markers"


def test_the_tables_cover_the_documented_types() -> None:
    marked = {m.group("what") for path in FILES for m in MARKER.finditer(path.read_text())}
    assert {"predictor fused", "predictor thesis", "robot ur-rtde", "sensor replay",
            "sensor simulated-operator", "output can-signals"} <= marked
