"""The Dashboard side of the fake controller: a banner, then one reply line per command.

Besides the commands reachflow uses (``pause``, ``play``, ``stop``, ``programState``,
``robotmode``, ``PolyscopeVersion``, ``is in remote control`` …), lines starting with
``fake`` steer the fake from a test: ``fake q J1 … J6`` (the arm moved in freedrive),
``fake remote true|false``, ``fake pendant pause`` (the operator pressed pause),
``fake safety N``, ``fake slider F``, ``fake register N V``. A real controller answers
those with "could not understand", like any unknown line.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from collections.abc import Callable

from reachflow_ur.fake.program import PAUSED, PAUSING, PLAYING, STOPPED, STOPPING, ProgramSim
from reachflow_ur.fake.tcp import TcpServer

BANNER = "Connected: Universal Robots Dashboard Server"
PROGRAM = "reachflow_fake.urp"
NOT_REMOTE = "Not in remote control"
PROGRAM_STATES = {
    PLAYING: "PLAYING", PAUSING: "PAUSED", PAUSED: "PAUSED", STOPPING: "STOPPED",
    STOPPED: "STOPPED",
}


class DashboardServer(TcpServer):
    def __init__(
        self,
        sim: ProgramSim,
        host: str,
        port: int,
        *,
        version: tuple[int, int, int, int],
        remote_control: bool,
        log: Callable[[str], None],
    ) -> None:
        self.sim = sim
        self.version = version
        self.remote_control = remote_control
        self._log = log
        super().__init__(host, port)

    @property
    def e_series(self) -> bool:
        return self.version[0] >= 5

    def accepted(self, sock: socket.socket) -> None:
        threading.Thread(target=self._session, args=(sock,), daemon=True).start()

    def _session(self, sock: socket.socket) -> None:
        buffer = b""
        try:
            sock.sendall(f"{BANNER}\n".encode())
            while True:
                chunk = sock.recv(4096)
                if not chunk:
                    return
                buffer += chunk
                while b"\n" in buffer:
                    raw, buffer = buffer.split(b"\n", 1)
                    line = raw.decode("utf-8", "replace").strip()
                    self._log(f"dashboard {time.monotonic_ns()} {line}")
                    reply = self.reply(line)
                    sock.sendall(f"{reply}\n".encode())
                    if line == "quit":
                        return
        except OSError:
            return
        finally:
            with contextlib.suppress(OSError):
                sock.close()

    def reply(self, line: str) -> str:
        sim = self.sim
        refused = self.e_series and not self.remote_control
        if line == "pause":
            if refused:
                return NOT_REMOTE
            return "Pausing program" if sim.pause() else "Failed to execute: pause"
        if line == "play":
            if refused:
                return NOT_REMOTE
            return "Starting program" if sim.play() else "Failed to execute: play"
        if line == "stop":
            if refused:
                return NOT_REMOTE
            return "Stopped" if sim.stop() else "Failed to execute: stop"
        if line == "programState":
            with sim.lock:
                state = PROGRAM_STATES.get(sim.runtime_state, "PLAYING")
            return f"{state} {PROGRAM}"
        if line == "robotmode":
            return "Robotmode: RUNNING"
        if line == "PolyscopeVersion":
            return "URSoftware {}.{}.{}.{} (Jan 01 2024)".format(*self.version)
        if line == "get loaded program":
            return f"Loaded program: /programs/{PROGRAM}"
        if line == "is in remote control" and self.version[:2] >= (5, 6):
            return "true" if self.remote_control else "false"
        if line == "quit":
            return "Disconnected"
        if line.startswith("fake "):
            return self._steer(line.split()[1:])
        return f"could not understand: '{line}'"

    def _steer(self, words: list[str]) -> str:
        sim = self.sim
        try:
            if words[0] == "q":
                sim.set_joints([float(w) for w in words[1:]])
            elif words[0] == "remote":
                self.remote_control = words[1] == "true"
            elif words == ["pendant", "pause"]:
                sim.pause()
            elif words[0] == "safety":
                with sim.lock:
                    sim.safety_mode = int(words[1])
                    if sim.safety_mode != 1:
                        sim.pause()
            elif words[0] == "slider":
                with sim.lock:  # the operator's setting: in effect at once
                    sim.slider = sim.speed_scaling = float(words[1])
            elif words[0] == "register":
                with sim.lock:
                    sim.registers[int(words[1])] = int(words[2])
            else:
                return f"fake: unknown steering command {' '.join(words)!r}"
        except (IndexError, ValueError) as exc:
            return f"fake: bad steering command ({exc})"
        return "ok"
