"""The plugin as users meet it: installed, cheap to import, its command and its docs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from reachflow_rerun.view import viewer_command

from reachflow.cli import main

ROOT = Path(__file__).resolve().parents[3]


def test_importing_the_plugin_and_loading_the_host_does_not_import_rerun() -> None:
    code = (
        "import sys, reachflow_rerun\n"
        "from reachflow.host import load_host\n"
        "host = load_host()\n"
        "assert host.component_type('output', 'rerun') is reachflow_rerun.RerunOutput\n"
        "print(sorted(m for m in sys.modules if m == 'rerun' or m.startswith('rerun_')))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_view_refuses_a_missing_session(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["view", str(tmp_path / "nope.rrd")]) == 2
    assert "nope.rrd: no such file" in capsys.readouterr().err


def test_view_opens_the_bundled_viewer_of_this_interpreter(tmp_path: Path) -> None:
    session = tmp_path / "s.rrd"
    assert viewer_command(session) == [sys.executable, "-m", "rerun", str(session)]
    web = viewer_command(session, web=True, web_port=9123)
    assert web[-3:] == ["--web-viewer", "--web-viewer-port", "9123"]


def test_the_pin_is_exact_and_is_what_is_installed() -> None:
    from importlib.metadata import requires, version

    pins = [r for r in requires("reachflow-rerun") or [] if r.startswith("rerun-sdk")]
    assert pins == [f"rerun-sdk=={version('rerun-sdk')}"]
