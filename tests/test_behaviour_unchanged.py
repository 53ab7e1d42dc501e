"""The event logs of ``make demo`` and of every evaluation workcell stay as they were.

The golden logs in ``tests/data/golden/`` were written by ``tools/golden_logs.py`` from
the code before the run graph was restructured (#8). A refactoring must give the same
events in the same order with the same values; it may add fields, never drop or change
one. A change meant to alter behaviour regenerates the logs on purpose (see the tool).
"""

from __future__ import annotations

import gzip
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import golden_logs  # noqa: E402

GOLDEN = ROOT / "tests" / "data" / "golden"


def _events(lines: list[str]) -> list[dict]:
    return [json.loads(line) for line in lines if line.strip()]


def _first_difference(golden: list[dict], now: list[dict]) -> str | None:
    """Where ``now`` departs from ``golden``: a missing, changed or extra event, or a
    golden field that is missing or different (fields only ``now`` has are allowed)."""
    for index, (old, new) in enumerate(zip(golden, now, strict=False)):
        for key, value in old.items():
            if key not in new:
                return f"event {index} ({old['type']} at t={old['t']}) lost field {key!r}"
            if new[key] != value:
                return (
                    f"event {index} ({old['type']} at t={old['t']}): {key} was {value!r}, "
                    f"now {new[key]!r}"
                )
    if len(golden) != len(now):
        return f"{len(golden)} events before, {len(now)} now"
    return None


@pytest.mark.parametrize(
    ("name", "workcell", "extra"),
    golden_logs.golden_runs(),
    ids=[run[0] for run in golden_logs.golden_runs()],
)
def test_event_log_is_unchanged(name: str, workcell: Path, extra: list[str], tmp_path: Path):
    log = tmp_path / f"{name}.jsonl"
    golden_logs.run_to_log(workcell, extra, tmp_path, log)
    with gzip.open(GOLDEN / f"{name}.jsonl.gz", "rt", encoding="utf-8") as f:
        golden = _events(f.read().splitlines())
    now = _events(log.read_text(encoding="utf-8").splitlines())
    assert golden, "the golden log is empty"
    assert _first_difference(golden, now) is None, _first_difference(golden, now)


def test_the_comparison_catches_a_changed_value():
    golden = [{"t": 1.0, "type": "robot", "state": "paused"}]
    assert _first_difference(golden, [{**golden[0], "state": "moving"}]) is not None
    assert _first_difference(golden, [{**golden[0], "extra": 1}]) is None
    assert _first_difference(golden, []) is not None
    assert _first_difference(golden, [{"t": 1.0, "type": "robot"}]) is not None
