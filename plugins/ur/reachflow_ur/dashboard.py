"""A client for the UR Dashboard server (TCP 29999): one text line per command and reply.

reachflow talks to the Dashboard server with its own small client rather than ur_rtde's
``DashboardClient`` because ``pause`` must not wait for its reply: the command is written
at once (that is the reaction latency that matters) and the reply is collected on the
next poll, so a slow or silent server can never stall the run thread. Commands are
pipelined; the server answers them in order, so replies are matched first in, first out.
"""

from __future__ import annotations

import contextlib
import select
import socket
import time
from collections import deque
from dataclasses import dataclass

BANNER_PREFIX = "Connected: Universal Robots Dashboard Server"
PAUSE_OK = "Pausing program"
PLAY_OK = "Starting program"
REMOTE_CONTROL_ADVICE = (
    "switch the teach pendant to Remote Control (PolyScope 5: the Local/Remote toggle at "
    "the top right; enable Remote Control first under Settings > System > Remote Control)"
)


class DashboardError(Exception):
    """The Dashboard server cannot be reached, or refused a command; the text says why."""


class DashboardClosed(DashboardError):
    """The connection ended or failed: reconnect before sending anything else."""


@dataclass(frozen=True)
class Reply:
    command: str
    text: str
    sent_at: float
    """``time.monotonic()`` when the command was written."""


def is_remote_control_refusal(reply: str) -> bool:
    """e-Series answers commands it will not take in Local mode with a line about remote
    control (``Not in remote control``, ``... only allowed in remote control mode``)."""
    return "remote" in reply.lower()


def refusal_message(command: str, reply: str) -> str:
    """One line telling the user what to do about a refused ``pause`` or ``play``."""
    if is_remote_control_refusal(reply):
        return (f"the Dashboard server refused {command!r} ({shown(reply)}): "
                f"{REMOTE_CONTROL_ADVICE}")
    return f"the Dashboard server refused {command!r}: {shown(reply)}"


class DashboardClient:
    """One connection to the Dashboard server."""

    def __init__(self, host: str, port: int, timeout_s: float = 2.0) -> None:
        self.host = host
        self.port = port
        self.timeout_s = timeout_s
        self._sock: socket.socket | None = None
        self._buffer = b""
        self._pending: deque[tuple[str, float]] = deque()

    @property
    def connected(self) -> bool:
        return self._sock is not None

    def connect(self) -> str:
        """Connect and read the banner; raises :class:`DashboardError` with advice."""
        self.close()
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self.timeout_s)
        except OSError as exc:
            raise DashboardError(
                f"cannot reach the Dashboard server at {self.host}:{self.port} ({exc}); check "
                "`host:`, the network cable and that the controller is on"
            ) from None
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.setblocking(False)  # reads wait in select() with a deadline, never in recv()
        self._sock, self._buffer = sock, b""
        self._pending.clear()
        try:
            banner = self._read_line(time.monotonic() + self.timeout_s)
        except DashboardError:
            self.close()
            raise
        if not banner.startswith(BANNER_PREFIX):
            self.close()
            raise DashboardError(
                f"{self.host}:{self.port} answered {shown(banner)}, not the UR Dashboard "
                "server banner"
            )
        return banner

    def request(self, command: str) -> str:
        """Send ``command`` and wait for its reply (start-up checks; not for pausing)."""
        for _ in self.replies():
            pass  # anything still owed to earlier commands is dropped first
        self.send(command)
        deadline = time.monotonic() + self.timeout_s
        while self._pending:
            line = self._read_line(deadline)
            issued, _ = self._pending.popleft()
            if issued == command and not self._pending:
                return line
        raise DashboardError(f"no reply to {command!r}")  # pragma: no cover - defensive

    def send(self, command: str) -> float:
        """Write one command line without waiting for the reply; returns when it was sent."""
        sock = self._require()
        try:
            sock.sendall(command.encode("utf-8") + b"\n")
        except OSError as exc:
            self.close()
            raise DashboardClosed(f"the Dashboard connection failed while sending: {exc}") from None
        sent = time.monotonic()
        self._pending.append((command, sent))
        return sent

    def replies(self) -> list[Reply]:
        """Replies that arrived since the last call, without blocking."""
        sock = self._require()
        while self._receive(sock):
            pass
        out: list[Reply] = []
        while b"\n" in self._buffer and self._pending:
            raw, self._buffer = self._buffer.split(b"\n", 1)
            command, sent = self._pending.popleft()
            out.append(Reply(command, raw.decode("utf-8", "replace").strip(), sent))
        return out

    def oldest_unanswered(self) -> float | None:
        """When the oldest command still waiting for its reply was sent, or None."""
        return self._pending[0][1] if self._pending else None

    def close(self) -> None:
        if self._sock is not None:
            with contextlib.suppress(OSError):
                self._sock.close()
        self._sock = None
        self._pending.clear()

    # ------------------------------------------------------------------ internals

    def _require(self) -> socket.socket:
        if self._sock is None:
            raise DashboardClosed("not connected to the Dashboard server")
        return self._sock

    def _receive(self, sock: socket.socket) -> bool:
        """Append what the socket holds to the buffer; False when nothing was ready."""
        try:
            chunk = sock.recv(4096)
        except (BlockingIOError, InterruptedError):
            return False
        except OSError as exc:
            self.close()
            raise DashboardClosed(f"the Dashboard connection failed: {exc}") from None
        if not chunk:
            self.close()
            raise DashboardClosed("the Dashboard server closed the connection")
        self._buffer += chunk
        return True

    def _read_line(self, deadline: float) -> str:
        sock = self._require()
        while b"\n" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise DashboardError(
                    f"the Dashboard server at {self.host}:{self.port} did not answer within "
                    f"{self.timeout_s:g} s"
                )
            readable, _, _ = select.select([sock], [], [], left)
            if readable:
                self._receive(sock)
        raw, self._buffer = self._buffer.split(b"\n", 1)
        return raw.decode("utf-8", "replace").strip()


SHOWN_CHARS = 120
"""What a server sent is echoed up to this many characters: a 10 KB banner from a wrong
host must not become a 10 KB error line."""


def shown(text: str) -> str:
    """``text`` quoted, cut to :data:`SHOWN_CHARS` with its length said when cut."""
    if len(text) <= SHOWN_CHARS:
        return repr(text)
    return f"{text[:SHOWN_CHARS]!r}… ({len(text):,} characters)"
