"""Run the workcells whose event logs must not change by accident, and write their logs.

``tests/test_behaviour_unchanged.py`` replays the same runs and compares every event with
the logs this writes into ``tests/data/golden/``: a refactoring must leave them as they
are (new fields may appear, nothing else). A change that is meant to alter behaviour
(a better predictor, a new reaction) regenerates them on purpose, says so in its commit
and shows what changed::

    .venv/bin/python tools/golden_logs.py tests/data/golden
"""

from __future__ import annotations

import gzip
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

EVAL = sorted((ROOT / "workcells" / "eval").glob("*.yaml"))
"""Prediction-only evaluation layouts (simulated operator, no robot)."""

DEMO_SESSION = {"reaches": 80, "seed": 7}
"""The session ``make demo`` writes for ``workcells/demo.yaml``."""


def golden_runs() -> list[tuple[str, Path, list[str]]]:
    """(name, workcell, extra run arguments) for every golden log."""
    runs = [(path.stem, path, []) for path in EVAL]
    sim = ROOT / "workcells" / "quality-control-sim.yaml"
    runs += [("qcsim", sim, []), ("qcsim-nopredict", sim, ["--no-predict"])]
    demo = ROOT / "workcells" / "demo.yaml"
    runs += [("demo", demo, []), ("demo-nopredict", demo, ["--no-predict"])]
    return runs


def run_to_log(workcell: Path, extra: list[str], folder: Path, log: Path) -> None:
    """Run a copy of ``workcell`` in ``folder`` (its library, plots and session there,
    never in the checkout) and write its event log to ``log``."""
    from reachflow.cli import main

    workcells = folder / "workcells"
    workcells.mkdir(parents=True, exist_ok=True)
    copy = workcells / workcell.name
    shutil.copy(workcell, copy)
    if workcell.stem == "demo":
        status = main([
            "simulate", str(copy), "--out", str(workcells / "demo-session.csv"),
            "--reaches", str(DEMO_SESSION["reaches"]), "--seed", str(DEMO_SESSION["seed"]),
            "--force",
        ])
        assert status == 0, "simulate failed"
    for library in (folder / "out").rglob("*.npz"):
        library.unlink()  # every run starts from an empty library, as `make demo` does
    status = main(["run", str(copy), "--events", str(log), *extra])
    assert status == 0, f"run {workcell.name} {extra} failed"


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, workcell, extra in golden_runs():
        with tempfile.TemporaryDirectory() as tmp:
            log = Path(tmp) / f"{name}.jsonl"
            run_to_log(workcell, extra, Path(tmp), log)
            with (out / f"{name}.jsonl.gz").open("wb") as raw, gzip.GzipFile(
                fileobj=raw, mode="wb", compresslevel=9, mtime=0
            ) as f:
                f.write(log.read_bytes())
        print(f"wrote {out / name}.jsonl.gz")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "tests" / "data" / "golden")
