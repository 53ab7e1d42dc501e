"""``reachflow monitor``: subscribe to ``reachflow/*/events/**`` and serve the live page.

Security posture: the monitor only subscribes (no publisher, no queryable) and its HTTP
routes are GET only, so nothing on the network can reach a robot through it. It binds
to loopback by default; binding any other address needs a token (``--token`` or the
``REACHFLOW_MONITOR_TOKEN`` environment variable), and the page and the API then
require it (``?token=`` or ``Authorization: Bearer``).
"""

from __future__ import annotations

import argparse
import contextlib
import ipaddress
import os
import socket
import sys
from pathlib import Path
from typing import Any

from reachflow.api import ComponentError
from reachflow_zenoh.transport import LOCATOR_HELP, Endpoints, check_locators

DEFAULT_HTTP = "127.0.0.1:8765"
DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
TOKEN_ENV = "REACHFLOW_MONITOR_TOKEN"
EVENTS_KEY = "reachflow/*/events/**"
AREAS_KEY = "reachflow/*/areas"


def add_monitor_command(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "monitor",
        help="a live web page of every workcell publishing events on Zenoh (read-only)",
        description="Subscribe to reachflow/*/events/** (what the `zenoh` output "
        "publishes) and serve a live page: one card per workcell (area, prediction and "
        "scores, robot state, target and hold reason, stops, the summary once a run "
        "ends) with a top view of its areas and the hand's track. GET /api/state gives "
        "the same as JSON. Read-only.",
    )
    p.add_argument("--listen", action="append", default=[], metavar="ENDPOINT",
                   help=f"listen on this endpoint (repeatable; {LOCATOR_HELP}); with "
                   f"neither --listen nor --connect: {DEFAULT_LISTEN}")
    p.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                   help="connect to this endpoint, a run's or a router's (repeatable)")
    p.add_argument("--http", default=DEFAULT_HTTP, metavar="HOST:PORT",
                   help="where to serve the page; beyond loopback it needs --token")
    p.add_argument("--token", default=None,
                   help=f"required of every request (default: ${TOKEN_ENV})")
    p.add_argument("--stale-s", type=float, default=5.0, metavar="S",
                   help="a workcell with no message for S seconds is marked stale")
    p.add_argument("--zenoh-config", type=Path, metavar="FILE",
                   help="a Zenoh JSON5 configuration file (TLS, access control)")
    p.add_argument("--multicast-scouting", action="store_true",
                   help="find peers by UDP multicast (off by default)")
    p.set_defaults(func=cmd_monitor)


def parse_http(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (``[::1]:8765`` for IPv6); a clear error for anything else."""
    host, sep, port = text.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ComponentError(f"--http {text!r}: give HOST:PORT, such as {DEFAULT_HTTP}")
    return host, int(port)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a host name: it may resolve anywhere


def cmd_monitor(args: argparse.Namespace) -> int:
    check_locators(args.listen, "--listen")
    check_locators(args.connect, "--connect")
    host, port = parse_http(args.http)
    token = args.token or os.environ.get(TOKEN_ENV) or None
    if not is_loopback(host) and token is None:
        raise ComponentError(
            f"--http {args.http}: serving beyond loopback needs a token: give --token "
            f"SECRET (or set {TOKEN_ENV}); the page and the API then require it"
        )
    if args.stale_s <= 0:
        raise ComponentError(f"--stale-s {args.stale_s:g}: give seconds > 0")
    listen = tuple(args.listen) or (() if args.connect else (DEFAULT_LISTEN,))
    endpoints = Endpoints(
        listen=listen, connect=tuple(args.connect),
        multicast_scouting=args.multicast_scouting, config_file=args.zenoh_config,
    )
    sock = _bind(host, port, args.http)
    return serve(sock, endpoints, token, args.stale_s)


def _bind(host: str, port: int, text: str) -> socket.socket:
    """The listening socket, bound here so that a taken port is a clear error and port 0
    gets a free one (the printed URL says which)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise ComponentError(f"--http {text}: cannot listen there: {exc.strerror or exc}") from None
    sock.listen(128)
    return sock


def _server_class() -> Any:
    import uvicorn

    class Server(uvicorn.Server):
        """uvicorn's server that ends the pages' event streams first when asked to stop
        (Ctrl-C), so stopping never cancels a stream mid-response."""

        def __init__(self, config: uvicorn.Config, before_exit: Any) -> None:
            super().__init__(config)
            self._before_exit = before_exit

        def handle_exit(self, sig: int, frame: Any) -> None:
            self._before_exit()
            super().handle_exit(sig, frame)

    return Server


def serve(sock: socket.socket, endpoints: Endpoints, token: str | None, stale_s: float) -> int:
    """Run until Ctrl-C: the Zenoh subscriber feeds the state, uvicorn serves it."""
    import uvicorn

    from reachflow_zenoh.monitor.feed import ZenohFeed
    from reachflow_zenoh.monitor.server import make_app
    from reachflow_zenoh.monitor.state import MonitorState

    state = MonitorState(stale_s=stale_s)
    app, hub = make_app(state, token)
    with ZenohFeed(endpoints, state, hub.changed):
        host, port = sock.getsockname()[:2]
        shown = f"[{host}]" if ":" in host else host
        suffix = "?token=..." if token else ""
        print(f"monitor: http://{shown}:{port}/{suffix}  (zenoh {endpoints.describe()})",
              flush=True)
        config = uvicorn.Config(
            app, log_level="warning", lifespan="on", access_log=False,
            timeout_graceful_shutdown=2,
        )
        server = _server_class()(config, hub.close_clients)
        with contextlib.suppress(KeyboardInterrupt):
            server.run(sockets=[sock])
    print("monitor: stopped", file=sys.stderr)
    return 0
