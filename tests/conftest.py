"""Fixtures several test modules share (a module that needs another host defines its own,
which takes precedence there)."""

from __future__ import annotations

from pathlib import Path

import pytest

from reachflow.host import PluginHost, load_host
from reachflow.testing import write_bench_workcell
from reachflow.workcell import Workcell, load_workcell


@pytest.fixture(scope="module")
def host() -> PluginHost:
    """Every installed plugin, loaded once per module."""
    return load_host()


@pytest.fixture
def bench_workcell(tmp_path: Path, host: PluginHost) -> Workcell:
    """The small bench of ``reachflow.testing``, loaded from a fresh folder."""
    return load_workcell(write_bench_workcell(tmp_path), host)
