"""Write docs/architecture.md's picture of the run graph: the dot source and its PNG.

The dot source is ``reachflow graph --format dot`` of the default simulation workcell
(the richest graph: a closed-loop operator, a robot with a scene, a task with services);
``tests/test_architecture_doc.py`` checks the committed source still equals it. The PNG
is rendered by Graphviz (Debian's ``graphviz`` package)::

    .venv/bin/python tools/render_run_graph.py
"""

from __future__ import annotations

import contextlib
import io
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORKCELL = ROOT / "workcells" / "quality-control-sim.yaml"
DOT = ROOT / "docs" / "images" / "run-graph.dot"
PNG = DOT.with_suffix(".png")


def graph_dot() -> str:
    from reachflow.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(["graph", str(WORKCELL), "--format", "dot"])
    if status != 0:
        raise SystemExit(f"reachflow graph failed ({status})")
    return out.getvalue()


def main() -> None:
    from reachflow.files import atomic_write

    with atomic_write(DOT) as f:
        f.write(graph_dot().encode())
    dot = shutil.which("dot")
    if dot is None:
        sys.exit(f"wrote {DOT}; install Graphviz (apt-get install graphviz) for the PNG")
    png = subprocess.run([dot, "-Tpng", "-Gdpi=110", str(DOT)], check=True,
                         capture_output=True).stdout
    with atomic_write(PNG) as f:
        f.write(png)
    print(f"wrote {DOT} and {PNG}")


if __name__ == "__main__":
    main()
