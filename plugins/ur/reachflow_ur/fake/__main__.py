"""``python -m reachflow_ur.fake``: run the fake UR controller until SIGTERM or Ctrl-C.

Options come from ``--config FILE`` (JSON) and a few flags; it prints ``READY`` once both
servers listen, and with ``--log-commands`` one line per Dashboard command and slider
change (``dashboard <monotonic_ns> <line>``), which is how a test or benchmark sees what
arrived and when (``time.monotonic_ns`` is one clock for every process on Linux).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from pathlib import Path
from typing import Any

from reachflow_ur.fake.dashboard_server import DashboardServer
from reachflow_ur.fake.program import ProgramConfig, ProgramSim
from reachflow_ur.fake.rtde_server import RtdeServer

DEFAULTS: dict[str, Any] = {
    "host": "127.0.0.1",
    "rtde_port": 30004,
    "dashboard_port": 29999,
    "version": [3, 15, 7, 106331],
    "frequency": None,
    "remote_control": True,
    "q": [0.0, -1.571, 1.571, -1.571, -1.571, 0.0],
    "program": {},
}


def load_config(path: str | None, inline: str | None) -> dict[str, Any]:
    config = dict(DEFAULTS)
    if path:
        config.update(json.loads(Path(path).read_text(encoding="utf-8")))
    if inline:
        config.update(json.loads(inline))
    return config


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m reachflow_ur.fake", description=__doc__)
    parser.add_argument("--config", help="JSON file with the fake's settings")
    parser.add_argument("--json", help="the same settings inline, applied after --config")
    parser.add_argument("--log-commands", action="store_true",
                        help="print every Dashboard command and slider change with its time")
    args = parser.parse_args(argv)
    config = load_config(args.config, args.json)
    a, b, c, d = (int(v) for v in config["version"])
    version = (a, b, c, d)
    frequency = float(config["frequency"] or (500.0 if version[0] >= 5 else 125.0))
    lock = threading.Lock()

    def log(line: str) -> None:
        if args.log_commands:
            with lock:
                sys.stdout.write(line + "\n")
                sys.stdout.flush()

    sim = ProgramSim(config["q"], ProgramConfig(**config["program"]))
    rtde = RtdeServer(sim, config["host"], int(config["rtde_port"]),
                      version=version, frequency=frequency, log=log)
    dashboard = DashboardServer(sim, config["host"], int(config["dashboard_port"]),
                                version=version, remote_control=bool(config["remote_control"]),
                                log=log)
    done = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: done.set())
    threading.Thread(target=rtde.serve_forever, daemon=True).start()
    threading.Thread(target=dashboard.serve_forever, daemon=True).start()
    with lock:
        print(f"READY rtde={config['rtde_port']} dashboard={config['dashboard_port']}",
              flush=True)
    done.wait()
    rtde.close()
    dashboard.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
