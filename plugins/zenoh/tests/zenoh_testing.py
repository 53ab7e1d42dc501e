"""Helpers the zenoh plugin's tests share: free ports, the bench workcell split in two,
``reachflow`` subprocesses, event logs, and a test-side Zenoh session."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

DATA = Path(__file__).parent / "data"
REACHFLOW = [sys.executable, "-m", "reachflow"]
COMPARED = ("area", "motion", "prediction", "robot")
"""The event types a split run must reproduce exactly."""
SESSION_REACHES = 6


def free_port() -> int:
    """A TCP port nobody listens on now (bound to port 0, then released)."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def locator(port: int) -> str:
    return f"tcp/127.0.0.1:{port}"


def bench(folder: Path, *, reaches: int = SESSION_REACHES, seed: int = 3) -> Path:
    """The bench workcell and a simulated session beside it in ``folder``."""
    from reachflow.host import load_host
    from reachflow.simulate import simulate_session, write_csv
    from reachflow.workcell import load_workcell

    folder.mkdir(parents=True, exist_ok=True)
    workcell = folder / "bench.yaml"
    workcell.write_text((DATA / "bench.yaml").read_text())
    areas = load_workcell(workcell, load_host()).areas
    write_csv(folder / "session.csv", simulate_session(areas, reaches, rng=seed))
    return workcell


def still_hand(path: Path, start: float = 0.0, samples: int = 15) -> Path:
    """A short positions CSV: the hand resting in area N (a publisher that comes back)."""
    rows = [f"{start + i / 30:.6f},0.30000,0.00000,0.80000" for i in range(samples)]
    path.write_text("t,x,y,z\n" + "\n".join(rows) + "\n")
    return path


def variant(workcell: Path, name: str, *, sensor: str | None = None,
            workcell_name: str | None = None, outputs: str | None = None) -> Path:
    """A copy of ``workcell`` with another sensor line, name or outputs block."""
    text = workcell.read_text()
    if sensor is not None:
        text = text.replace("sensor: {type: replay, positions: session.csv}", f"sensor: {sensor}")
    if workcell_name is not None:
        text = text.replace("name: zenoh-bench", f"name: {workcell_name}")
    if outputs is not None:
        text += f"\noutputs:\n{outputs}\n"
    path = workcell.with_name(name)
    path.write_text(text)
    return path


def start(*args: str, **kwargs: Any) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [*REACHFLOW, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        **kwargs,
    )


def finish(process: subprocess.Popen[str], timeout: float = 120) -> tuple[int, str, str]:
    """Wait for ``process``; its exit status, stdout and stderr."""
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate()
        raise AssertionError(f"{process.args} did not end:\n{out}\n{err}") from None
    return process.returncode, out, err


def stop(process: subprocess.Popen[str]) -> None:
    """Ctrl-C, then kill: for servers the test started."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def events(path: Path, types: tuple[str, ...] = COMPARED) -> list[dict[str, Any]]:
    with path.open() as file:
        return [e for e in map(json.loads, file) if e["type"] in types]


def summary(path: Path) -> dict[str, Any]:
    (found,) = events(path, ("summary",))
    return found


def wait_until(condition: Callable[[], Any], what: str, timeout: float = 60.0) -> Any:
    """Poll ``condition`` until it is truthy; fail saying ``what`` never happened."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"never happened within {timeout:g} s: {what}")
        time.sleep(0.1)


def session(connect: list[str] | None = None, listen: list[str] | None = None) -> Any:
    import zenoh

    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("scouting/multicast/enabled", "false")
    if connect:
        config.insert_json5("connect/endpoints", json.dumps(connect))
    if listen:
        config.insert_json5("listen/endpoints", json.dumps(listen))
    return zenoh.open(config)


@contextlib.contextmanager
def matched_publisher(zsession: Any, key: str, timeout: float = 30) -> Iterator[Any]:
    """A reliable, blocking publisher on ``key``, once a subscriber matches it."""
    import zenoh

    publisher = zsession.declare_publisher(
        key, congestion_control=zenoh.CongestionControl.BLOCK,
        reliability=zenoh.Reliability.RELIABLE,
    )
    matched = threading.Event()
    listener = publisher.declare_matching_listener(
        lambda status: matched.set() if status.matching else None
    )
    assert publisher.matching_status.matching or matched.wait(timeout), f"nobody on {key}"
    listener.undeclare()
    yield publisher
    publisher.undeclare()


def read_url(url: str, token: str | None = None) -> tuple[int, bytes]:
    request = urllib.request.Request(url)
    if token is not None:
        request.add_header("Authorization", f"Bearer {token}")
    try:
        with urllib.request.urlopen(request, timeout=10) as response:
            return response.status, response.read()
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read()


def monitor_url(process: subprocess.Popen[str]) -> str:
    """The URL the monitor printed on its first line (``monitor: http://...``)."""
    assert process.stdout is not None
    line = process.stdout.readline()
    if not line.startswith("monitor: http://"):
        ended = process.poll() is not None
        raise AssertionError(line + (process.stderr.read() if ended else ""))
    return line.split()[1].split("?")[0].rstrip("/")


def environ() -> dict[str, str]:
    return {**os.environ, "PYTHONUNBUFFERED": "1"}
