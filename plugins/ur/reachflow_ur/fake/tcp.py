"""The part both fake controller servers share: listen, accept, hand each client over."""

from __future__ import annotations

import contextlib
import socket
import threading


class TcpServer:
    """Accepts clients on ``host:port`` until closed; each goes to :meth:`accepted`."""

    def __init__(self, host: str, port: int) -> None:
        self._listener = socket.create_server((host, port), reuse_port=False)
        self._stop = threading.Event()

    def serve_forever(self) -> None:
        while not self._stop.is_set():
            try:
                sock, _ = self._listener.accept()
            except OSError:
                break
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.accepted(sock)

    def accepted(self, sock: socket.socket) -> None:
        """Serve one client; must not block the accept loop."""
        raise NotImplementedError

    def close(self) -> None:
        self._stop.set()
        with contextlib.suppress(OSError):
            self._listener.close()
