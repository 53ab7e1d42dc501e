"""Runs ``fakenect_reader.py`` on a recording and loads what it saved."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

READER = Path(__file__).resolve().parent / "fakenect_reader.py"


@dataclass
class Reading:
    report: dict[str, Any]
    rgb: np.ndarray = field(default_factory=lambda: np.zeros((0, 480, 640, 3), np.uint8))
    depth_mm: np.ndarray = field(default_factory=lambda: np.zeros((0, 480, 640), np.uint16))
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    seq: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    stdout: str = ""

    @property
    def events(self) -> list[dict[str, Any]]:
        return self.report["events"]

    def sensor_events(self) -> list[dict[str, Any]]:
        return [e for e in self.events if e["type"] == "sensor"]


def read_fakenect(
    env: dict[str, str],
    recording: Path,
    out: Path,
    *,
    seconds: float,
    max_frames: int = 1_000_000,
    options: dict[str, Any] | None = None,
) -> Reading:
    """Run the kinect source on ``recording`` in a subprocess (it must exit cleanly)."""
    run_env = {**env, "FAKENECT_PATH": str(recording)}
    command = [sys.executable, str(READER), str(out), str(seconds), str(max_frames)]
    command.append(json.dumps(options or {}))
    done = subprocess.run(
        command, env=run_env, capture_output=True, text=True, timeout=seconds + 15
    )
    assert done.returncode == 0, f"reader crashed ({done.returncode}):\n{done.stderr[-3000:]}"
    report = json.loads(out.with_suffix(".json").read_text())
    reading = Reading(report, stdout=done.stdout)
    npz = out.with_suffix(".npz")
    if npz.exists():
        with np.load(npz, allow_pickle=False) as data:
            reading.rgb = data["rgb"]
            reading.depth_mm = data["depth_mm"]
            reading.t = data["t"]
            reading.seq = data["seq"]
    return reading
