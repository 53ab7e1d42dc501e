"""``reachflow view SESSION.rrd [--at T] [--web]``: open a saved session in Rerun's viewer.

The viewer is the one rerun-sdk bundles (``python -m rerun``), so the version that wrote
the file reads it. ``--web`` serves it to a browser instead of opening a window (a
machine without a display, or a colleague's browser on another machine).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path
from typing import Any

WEB_PORT = 9090


def add_view_command(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "view",
        help="open a saved session (.rrd, from the rerun output) in Rerun's viewer",
        description="Open a session the rerun output saved. The timeline `t` is the run's "
        "clock: the times `reachflow eval` lists for late and wrong reaches are times "
        "on it.",
    )
    p.add_argument("session", type=Path, help="an .rrd file written by {type: rerun, save: ...}")
    p.add_argument("--web", action="store_true",
                   help="serve it to the web viewer (http://127.0.0.1:PORT) instead of a window")
    p.add_argument("--web-port", type=int, default=WEB_PORT, dest="view_web_port",
                   help=f"the web viewer's port with --web (default {WEB_PORT})")
    p.set_defaults(func=cmd_view)


def viewer_command(session: Path, web: bool = False, web_port: int = WEB_PORT) -> list[str]:
    """The command that opens ``session``: the bundled viewer of this interpreter's rerun."""
    command = [sys.executable, "-m", "rerun", str(session)]
    if web:
        command += ["--web-viewer", "--web-viewer-port", str(web_port)]
    return command


def cmd_view(args: argparse.Namespace) -> int:
    session: Path = args.session
    if not session.is_file():
        print(f"reachflow: error: {session}: no such file; give the .rrd that "
              "`{type: rerun, save: FILE}` wrote", file=sys.stderr)
        return 2
    command = viewer_command(session, args.web, args.view_web_port)
    if args.web:
        print(f"reachflow: serving {session} at http://127.0.0.1:{args.view_web_port}",
              flush=True)
    try:
        return subprocess.run(command, check=False).returncode
    except KeyboardInterrupt:
        return 130
