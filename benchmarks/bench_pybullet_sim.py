"""How much faster than real time the simulated QC workcell runs, pybullet vs kinematic.

Runs ``workcells/quality-control-sim.yaml`` (no outputs, an in-memory library) once with
the ``pybullet`` robot and once with its robot line replaced by the built-in
``kinematic`` robot (the ``pybullet-operator`` needs the PyBullet scene, so that run's
sensor is the core ``simulated-operator``, same seed, its own session length), and prints
simulated seconds per wall second for each: the
difference is what the PyBullet scene (joint sync, hand–arm distances every step)
costs. Goal (issue 3): at least 20x real time on 2 cores. No asserts: a measurement.

    .venv/bin/python benchmarks/bench_pybullet_sim.py
"""

from __future__ import annotations

import re
import tempfile
import time
from pathlib import Path

SIM_WORKCELL = Path(__file__).resolve().parents[1] / "workcells" / "quality-control-sim.yaml"
KINEMATIC_LINE = "robot: {type: kinematic, speed: 1.0}"


def run_once(text: str) -> tuple[float, dict]:
    """Run a workcell text; returns (wall seconds, summary)."""
    from reachflow.host import load_host
    from reachflow.run import Run, RunOptions
    from reachflow.workcell import load_workcell

    # The workcell's relative paths (the library) resolve next to the original file.
    with tempfile.NamedTemporaryFile(
        "w", suffix=".yaml", dir=SIM_WORKCELL.parent, prefix=".bench-", delete=False
    ) as handle:
        handle.write(text)
    path = Path(handle.name)
    try:
        host = load_host()
        workcell = load_workcell(path, host)
        options = RunOptions(use_outputs=False, use_library_file=False)
        started = time.perf_counter()
        summary = Run(workcell, host, options).execute()
        return time.perf_counter() - started, summary
    finally:
        path.unlink()


def main() -> None:
    text = SIM_WORKCELL.read_text()
    kinematic = re.sub(r"^robot: .*$", KINEMATIC_LINE, text, count=1, flags=re.M)
    kinematic = re.sub(r"^sensor: .*$", "sensor: {type: simulated-operator, seed: 0}", kinematic,
                       count=1, flags=re.M)
    print(f"{'robot':10} {'sim s':>8} {'wall s':>8} {'x real time':>12}")
    for name, variant in (("pybullet", text), ("kinematic", kinematic)):
        wall, summary = run_once(variant)
        sim_s = float(summary.get("sim_s") or summary.get("duration_s") or 0.0)
        print(f"{name:10} {sim_s:8.1f} {wall:8.2f} {sim_s / wall:12.1f}")


if __name__ == "__main__":
    main()
