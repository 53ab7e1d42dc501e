"""Start, kill, restart and steer a fake controller process from a test or a benchmark.

The ports are fixed (ur_rtde always connects to 30004), so only one fake may run on a
machine at a time: :class:`FakeController` holds an exclusive lock file for as long as
its process may run, waits for the ports to be free before starting, and waits for them
to be free again after stopping it.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import IO, Any

HOST = "127.0.0.1"
RTDE_PORT = 30004
DASHBOARD_PORT = 29999
LOCK_FILE = Path(tempfile.gettempdir()) / "reachflow-ur-fake-controller.lock"


class FakeControllerError(RuntimeError):
    pass


def port_in_use(port: int, host: str = HOST) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.settimeout(0.2)
        return sock.connect_ex((host, port)) == 0


def wait_ports_free(ports: tuple[int, ...], timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while any(port_in_use(p) for p in ports):
        if time.monotonic() > deadline:
            busy = [p for p in ports if port_in_use(p)]
            raise FakeControllerError(
                f"port(s) {busy} on {HOST} are in use by another program; the fake UR "
                "controller needs them"
            )
        time.sleep(0.05)


class FakeController:
    """One fake controller process (see :mod:`reachflow_ur.fake`)."""

    def __init__(self, config: dict[str, Any] | None = None, *, lock_timeout_s: float = 120.0):
        self.config = dict(config or {})
        self.ports = (
            int(self.config.get("rtde_port", RTDE_PORT)),
            int(self.config.get("dashboard_port", DASHBOARD_PORT)),
        )
        self._lock_timeout_s = lock_timeout_s
        self._lock_file: IO[str] | None = None
        self._process: subprocess.Popen[str] | None = None
        self._lines: list[str] = []
        self._cond = threading.Condition()

    # ------------------------------------------------------------------ lifecycle

    def __enter__(self) -> FakeController:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def start(self, timeout_s: float = 15.0) -> None:
        """Start the process (taking the machine-wide lock first) and wait for READY."""
        self._acquire_lock()
        wait_ports_free(self.ports)
        with self._cond:
            self._lines = []
        self._process = subprocess.Popen(
            [sys.executable, "-m", "reachflow_ur.fake", "--log-commands",
             "--json", json.dumps(self.config)],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            bufsize=1,
        )
        threading.Thread(target=self._read, args=(self._process,), daemon=True).start()
        if not self.wait_for_line(lambda line: line.startswith("READY"), timeout_s):
            self.stop()
            raise FakeControllerError("the fake UR controller did not start")

    def kill(self) -> None:
        """SIGKILL: the controller vanishes, as on a power cut (the lock stays held)."""
        process, self._process = self._process, None
        if process is not None and process.poll() is None:
            process.kill()
            process.wait()
        wait_ports_free(self.ports)

    def restart(self) -> None:
        self.kill()
        self.start()

    def freeze(self) -> None:
        """SIGSTOP: sockets stay open, nothing arrives (a hung controller, a pulled cable)."""
        if self._process is not None:
            os.kill(self._process.pid, signal.SIGSTOP)

    def thaw(self) -> None:
        if self._process is not None:
            os.kill(self._process.pid, signal.SIGCONT)

    def stop(self) -> None:
        process, self._process = self._process, None
        if process is not None and process.poll() is None:
            os.kill(process.pid, signal.SIGCONT)
            process.terminate()
            try:
                process.wait(5.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        with contextlib.suppress(FakeControllerError):
            wait_ports_free(self.ports)
        self._release_lock()

    # ------------------------------------------------------------------ observing

    def commands(self) -> list[tuple[int, str]]:
        """Dashboard commands that arrived since the last start: (``time.monotonic_ns()`` on
        arrival, line)."""
        with self._cond:
            lines = list(self._lines)
        out = []
        for line in lines:
            parts = line.split(" ", 2)
            if parts[0] == "dashboard" and len(parts) == 3:
                out.append((int(parts[1]), parts[2]))
        return out

    def wait_for_command(self, command: str, after_ns: int = 0, timeout_s: float = 5.0
                         ) -> int | None:
        """Arrival time of the first ``command`` after ``after_ns``, or None on timeout."""
        found: list[int] = []

        def match(line: str) -> bool:
            parts = line.split(" ", 2)
            arrived = len(parts) == 3 and parts[0] == "dashboard" and parts[2] == command
            if arrived and int(parts[1]) > after_ns:
                found.append(int(parts[1]))
                return True
            return False

        return found[0] if self.wait_for_line(match, timeout_s) else None

    def wait_for_line(self, predicate: Any, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        seen = 0
        with self._cond:
            while True:
                for line in self._lines[seen:]:
                    if predicate(line):
                        return True
                seen = len(self._lines)
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)

    def steer(self, line: str) -> str:
        """Send one Dashboard line (``fake q …``, ``programState`` …) and return the reply."""
        with socket.create_connection((HOST, self.ports[1]), timeout=5.0) as sock:
            stream = sock.makefile("rw", encoding="utf-8", newline="\n")
            stream.readline()  # banner
            stream.write(line + "\n")
            stream.flush()
            return stream.readline().strip()

    # ------------------------------------------------------------------ internals

    def _read(self, process: subprocess.Popen[str]) -> None:
        assert process.stdout is not None
        for line in process.stdout:
            with self._cond:
                self._lines.append(line.rstrip("\n"))
                self._cond.notify_all()

    def _acquire_lock(self) -> None:
        if self._lock_file is not None:
            return
        handle = LOCK_FILE.open("a")
        deadline = time.monotonic() + self._lock_timeout_s
        while True:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    handle.close()
                    raise FakeControllerError(
                        f"another fake UR controller is running (lock {LOCK_FILE})"
                    ) from None
                time.sleep(0.1)
        self._lock_file = handle

    def _release_lock(self) -> None:
        handle, self._lock_file = self._lock_file, None
        if handle is not None:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()
