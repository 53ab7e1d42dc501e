"""``gui: true`` opens a real PyBullet window, here on a virtual screen (Xvfb).

Watching must not change what is simulated: the window only shows the scene, so a run
with it gives the same events as the same run headless.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.workcell import load_workcell

SIM_WORKCELL = Path(__file__).resolve().parents[3] / "workcells" / "quality-control-sim.yaml"
SENSOR = "sensor: {type: pybullet-operator, duration_s: 180, seed: 0}"
ROBOT = "robot: {type: pybullet, speed: 1.0, base_position: [1.35, 0.0, 0.72]}"


@pytest.fixture(scope="module")
def display() -> Iterator[str]:
    """A virtual screen for the test's process, stopped afterwards."""
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        pytest.fail("Xvfb is not installed: run plugins/pybullet/system-deps.sh")
    number = 90 + os.getpid() % 100
    server = subprocess.Popen(
        [xvfb, f":{number}", "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 10.0
    while not Path(f"/tmp/.X11-unix/X{number}").exists():
        if server.poll() is not None or time.monotonic() > deadline:
            server.kill()
            pytest.fail(f"Xvfb did not start on :{number}")
        time.sleep(0.05)
    previous = os.environ.get("DISPLAY")
    os.environ["DISPLAY"] = f":{number}"
    try:
        yield os.environ["DISPLAY"]
    finally:
        if previous is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = previous
        server.terminate()
        server.wait(timeout=10)


def run(folder: Path, gui: bool) -> list[dict]:
    text = SIM_WORKCELL.read_text()
    assert SENSOR in text and ROBOT in text
    text = text.replace(SENSOR, "sensor: {type: pybullet-operator, duration_s: 4, seed: 2}")
    text = text.replace(ROBOT, ROBOT[:-1] + f", gui: {'true' if gui else 'false'}}}")
    text = text.replace("  library: ../out/sim/motions.npz\n", "")
    text = text[: text.index("outputs:")]
    folder.mkdir()
    (folder / "sim.yaml").write_text(text)
    host = load_host()
    log = folder / "events.jsonl"
    Run(load_workcell(folder / "sim.yaml", host), host, RunOptions(event_logs=[log])).execute()
    return [json.loads(line) for line in log.read_text().splitlines()]


def test_a_run_with_a_window_gives_the_same_events_as_headless(display, tmp_path):
    watched = run(tmp_path / "gui", gui=True)
    headless = run(tmp_path / "direct", gui=False)
    assert watched[-1]["type"] == "summary" and watched[-1]["ended_by"] == "data ended"
    assert any(e["type"] == "robot" and e["state"] == "moving" for e in watched)
    assert watched == headless


def test_without_a_screen_the_run_fails_with_advice_instead_of_exiting(tmp_path, monkeypatch):
    # PyBullet would end the process ("cannot connect to X server"); the robot says why.
    from reachflow.run import RunError

    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(RunError, match=r"robot: gui: true needs a screen, but DISPLAY is not"):
        run(tmp_path / "no-screen", gui=True)


@pytest.mark.parametrize(
    ("display", "expected"),
    [
        ("", "DISPLAY is not set"),
        (":987", "no X server listens on display :987"),
        ("unix:987.0", "no X server listens on display unix:987.0"),
        ("otherhost:0", None),  # a remote display cannot be checked without trying it
    ],
)
def test_display_problems_are_named(display: str, expected: str | None) -> None:
    from reachflow_pybullet.robot import display_problem

    problem = display_problem({"DISPLAY": display} if display else {})
    if expected is None:
        assert problem is None
    else:
        assert problem is not None and expected in problem
