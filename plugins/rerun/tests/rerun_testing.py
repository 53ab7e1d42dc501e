"""Reading a saved session back with Rerun's own reader (``rerun.chunk.RrdReader``, the
reader of the pinned rerun-sdk), into plain Python rows the tests compare with the event
log; and the bench workcell with a ``rerun`` output."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import pyarrow as pa
import rerun as rr

from reachflow.testing import write_bench_workcell

Row = dict[str, Any]
ROW_ID = "rerun.controls.RowId"


def read_session(path: Path) -> dict[str, list[Row]]:
    """Entity path -> its rows, in time order, then in the order they were logged (row
    ids are time-ordered); a row maps each component column (``Points3D:positions``) to
    its value, and ``t`` to seconds (absent when static)."""
    rows: dict[str, list[Row]] = defaultdict(list)
    for chunk in rr.chunk.RrdReader(path).stream():
        batch = chunk.to_record_batch()
        columns: dict[str, list[Any]] = {}
        for name in batch.schema.names:
            if name == ROW_ID:
                columns[name] = batch.column(name).to_pylist()
                continue
            if name.startswith("rerun.controls"):
                continue
            column = batch.column(name)
            if pa.types.is_duration(column.type):
                columns[name] = [v / 1e9 for v in column.cast(pa.int64()).to_pylist()]
            else:
                columns[name] = column.to_pylist()
        for i in range(batch.num_rows):
            rows[chunk.entity_path].append({name: values[i] for name, values in columns.items()})
    for entity_rows in rows.values():
        entity_rows.sort(key=lambda row: (row.get("t", -1.0), row[ROW_ID]))
        for row in entity_rows:
            del row[ROW_ID]
    return dict(rows)


def timed(session: dict[str, list[Row]], entity: str) -> list[Row]:
    """The rows of ``entity`` on the timeline (its static row, a style, left out)."""
    return [row for row in session.get(entity, []) if "t" in row]


def read_events(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def bench_with_rerun(folder: Path, options: str = "save: session.rrd", **kwargs: Any) -> Path:
    """The bench workcell with a rerun output and an event log of every hand sample."""
    outputs = (
        f"  - {{type: rerun, {options}}}\n"
        "  - {type: event-log, path: run.jsonl, hands: true}\n"
    )
    return write_bench_workcell(folder, outputs=outputs, **kwargs)


class Emitted:
    """An ``emit`` for a component context: keeps the events, stamped with the clock."""

    def __init__(self, clock: Any) -> None:
        self.clock = clock
        self.events: list[dict[str, Any]] = []

    def __call__(self, type: str, **fields: Any) -> dict[str, Any]:
        event = {"t": self.clock.now(), "type": type, **fields}
        self.events.append(event)
        return event


def rerun_output(folder: Path, clock: Any, services: Any = None, **options: Any):
    """A ``rerun`` output of the bench workcell in ``folder``, built in code, not open."""
    from reachflow_rerun import RerunOutput

    from reachflow.components import ComponentContext
    from reachflow.host import load_host
    from reachflow.services import ServiceDirectory
    from reachflow.workcell import load_workcell

    workcell = load_workcell(write_bench_workcell(folder), load_host())
    emitted = Emitted(clock)
    context = ComponentContext(workcell, clock, emitted, "outputs[0]",
                               services=services or ServiceDirectory())
    return RerunOutput({"save": "session.rrd", **options}, context), emitted
