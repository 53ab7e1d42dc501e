"""A third-party plugin, installed the way pip would, seen through the real CLI.

Two distributions under tests/data/plugins/ are "installed" into a temporary folder as
pip would lay them out (the package plus a ``*.dist-info`` with ``METADATA`` and
``entry_points.txt``, read from each ``pyproject.toml``), and put on ``PYTHONPATH`` of a
``reachflow`` subprocess started through its console-script entry point:

- ``reachflow-hello`` adds a sensor ``hello-wave`` and an output ``hello-counter``;
- ``reachflow-broken`` raises on import. The host must report it and carry on, and a
  workcell that needs it must fail validation naming that error.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

import pytest

DATA = Path(__file__).resolve().parent / "data" / "plugins"
BROKEN_ERROR = "reachflow-broken is broken on purpose (test data)"

HELLO_WORKCELL = """\
reachflow: 1
name: hello-bench
sensor:
  type: hello-wave
  waves: 2
areas:
  N: {center: [0.3, 0.0, 0.8], radius: 0.08, height: 0.1}
  QC1_in: {center: [0.7, -0.35, 0.8], radius: 0.08, height: 0.1}
prediction: {learn: frozen}   # nothing to learn: this is about the plugin, and it is fast
outputs:
  - {type: hello-counter, path: counts.json}
"""

BROKEN_WORKCELL = """\
reachflow: 1
name: broken-bench
sensor:
  type: hello-wave
areas:
  N: {center: [0.3, 0.0, 0.8], radius: 0.08, height: 0.1}
outputs:
  - {type: hello-counter}
  - {type: broken-widget}
"""
BROKEN_TYPE_LINE = 9  # the line of `- {type: broken-widget}` above


def install_like_pip(project: Path, site: Path) -> dict[str, Any]:
    """Lay out ``project`` in ``site`` as ``pip install --no-deps --target site`` would."""
    meta = tomllib.loads((project / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    name, version = meta["name"], meta["version"]
    for package in project.iterdir():
        if package.is_dir() and (package / "__init__.py").exists():
            shutil.copytree(package, site / package.name)
    dist_info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    dist_info.mkdir()
    (dist_info / "METADATA").write_text(
        f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n", encoding="utf-8"
    )
    groups = meta.get("entry-points", {})
    lines = []
    for group, entries in groups.items():
        lines.append(f"[{group}]")
        lines.extend(f"{ep_name} = {target}" for ep_name, target in entries.items())
    (dist_info / "entry_points.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return meta


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    site = tmp_path_factory.mktemp("site-packages")
    install_like_pip(DATA / "reachflow-hello", site)
    install_like_pip(DATA / "reachflow-broken", site)
    return site


def reachflow_cli(site: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """Run the installed ``reachflow`` console script with ``site`` on its path."""
    script = Path(sys.executable).with_name("reachflow")
    assert script.exists(), f"console script {script} missing; run `make install`"
    env = {k: v for k, v in os.environ.items() if k != "REACHFLOW_DISABLE_PLUGIN_AUTOLOAD"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(site), env.get("PYTHONPATH")]))
    return subprocess.run(
        [str(script), *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )


def test_install_layout_matches_the_test_data(site: Path) -> None:
    # Guard for the helper above: versions and entry points come from the pyproject files.
    assert (site / "reachflow_hello-0.3.0.dist-info" / "entry_points.txt").read_text() == (
        "[reachflow]\nhello = reachflow_hello\n"
    )
    assert (site / "reachflow_broken" / "__init__.py").exists()


def test_plugins_json_lists_the_plugin_and_reports_the_broken_one(
    site: Path, tmp_path: Path
) -> None:
    result = reachflow_cli(site, "plugins", "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    plugins = {entry["name"]: entry for entry in json.loads(result.stdout)}
    for entry in plugins.values():
        assert set(entry) == {
            "name", "distribution", "version", "hooks", "component_types", "error"
        }

    hello = plugins["hello"]
    assert hello["distribution"] == "reachflow-hello"
    assert hello["version"] == "0.3.0"
    assert hello["error"] is None
    assert {"output:hello-counter", "sensor:hello-wave"} <= set(hello["component_types"])
    assert "reachflow_component_types" in hello["hooks"]

    broken = plugins["broken"]
    assert broken["distribution"] == "reachflow-broken"
    assert broken["version"] == "0.0.1"
    assert broken["component_types"] == []
    assert "RuntimeError" in broken["error"]
    assert BROKEN_ERROR in broken["error"]


def test_workcell_using_the_plugins_types_validates(site: Path, tmp_path: Path) -> None:
    (tmp_path / "hello.yaml").write_text(HELLO_WORKCELL, encoding="utf-8")
    result = reachflow_cli(site, "validate", "hello.yaml", cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr


def test_workcell_needing_the_broken_plugin_fails_validation_naming_its_error(
    site: Path, tmp_path: Path
) -> None:
    (tmp_path / "bad.yaml").write_text(BROKEN_WORKCELL, encoding="utf-8")
    result = reachflow_cli(site, "validate", "bad.yaml", cwd=tmp_path)
    assert result.returncode == 2
    output = result.stdout + result.stderr
    assert "Traceback" not in output
    located = [
        line for line in output.splitlines()
        if re.match(rf"\S*bad\.yaml:{BROKEN_TYPE_LINE}:\d+: outputs\[1\]\.type: ", line)
    ]
    assert located, output
    assert BROKEN_ERROR in located[0]
    assert "broken" in located[0].split(BROKEN_ERROR)[0]  # names the plugin before its error


def test_the_plugins_output_receives_the_run_events(site: Path, tmp_path: Path) -> None:
    (tmp_path / "hello.yaml").write_text(HELLO_WORKCELL, encoding="utf-8")
    result = reachflow_cli(site, "run", "hello.yaml", cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    counts = json.loads((tmp_path / "counts.json").read_text(encoding="utf-8"))
    # run_end comes after the summary event, so the counter has seen exactly one.
    assert counts["summary"] == 1
    # Two waves N -> QC1_in -> N: the hand enters an area at least four times.
    assert counts.get("area", 0) >= 4
