"""End to end: a workcell with a ``can-signals`` output run through reachflow's Run; a
second node on the virtual bus sees one event frame per robot pause and resume."""

from __future__ import annotations

import json
from pathlib import Path

import can
from can_testing import receive
from reachflow_can.frames import (
    DEFAULT_EVENT_LAYOUT,
    DEFAULT_STATE_LAYOUT,
    STATE_CODES,
    EventKind,
    Layout,
)

from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.testing import write_bench_workcell
from reachflow.workcell import load_workcell

CHANNEL = "test-xyz"
REPEAT = 2
OUTPUTS = f"""\
  - {{type: can-signals, interface: virtual, channel: {CHANNEL}, repeat: {REPEAT},
      period_s: 0.02}}
"""
HOLDS = {"stopping", "paused", "waiting", "lost"}


def test_every_pause_and_resume_of_a_run_reaches_the_bus(tmp_path: Path) -> None:
    path = write_bench_workcell(tmp_path, outputs=OUTPUTS)
    log = tmp_path / "events.jsonl"
    host = load_host()
    workcell = load_workcell(path, host)
    receiver = can.Bus(interface="virtual", channel=CHANNEL, ignore_config=True)
    try:
        summary = Run(workcell, host, RunOptions(event_logs=[log])).execute()
        frames = receive(receiver)
    finally:
        receiver.shutdown()
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert summary["stops"] >= 1, "the workcell should pause the robot at least once"
    assert not [e for e in events if e["type"] == "warning"]

    event_layout, state_layout = Layout(DEFAULT_EVENT_LAYOUT), Layout(DEFAULT_STATE_LAYOUT)
    announced = [event_layout.decode(m.data) for m in frames if m.arbitration_id == 0x6A0]
    states = [state_layout.decode(m.data) for m in frames if m.arbitration_id == 0x6A1]
    assert None not in announced and None not in states, "a frame failed its checksum"

    # Each event goes out REPEAT times, copies numbered, events counted 1, 2, 3 ...
    by_counter: dict[int, list[dict[str, int]]] = {}
    for frame in announced:
        by_counter.setdefault(frame["counter"], []).append(frame)
    assert list(by_counter) == list(range(1, len(by_counter) + 1))
    for copies in by_counter.values():
        assert [c["copy"] for c in copies] == list(range(REPEAT))
        assert len({(c["event"], c["state"], c["target"]) for c in copies}) == 1
    sent = [copies[0] for copies in by_counter.values()]
    assert sent[-1]["event"] == EventKind.END and not sent[-1]["flags"] & 0x01

    # The robot state changes into or out of a hold, in the run's own log, in order:
    robot = [e for e in events if e["type"] == "robot"]
    changes = [
        now for before, now in zip([None, *robot], robot, strict=False)
        if (before is None or before["state"] != now["state"])
        and (now["state"] in HOLDS or (before is not None and before["state"] in HOLDS))
    ]
    assert [f["state"] for f in sent[:-1]] == [STATE_CODES[e["state"]] for e in changes]
    joint_codes = {"home": 1, "q1": 2, "q2": 3}
    assert [f["target"] for f in sent[:-1]] == [joint_codes.get(e["target"], 0) for e in changes]
    # ... and every robot event that entered "paused" is announced as a pause or standstill.
    paused = [e for e in changes if e["state"] == "paused"]
    assert paused
    assert [f["event"] for f in sent[:-1] if f["state"] == STATE_CODES["paused"]] == [
        EventKind.STANDSTILL if "stopping" in _before(robot, e) else EventKind.PAUSE
        for e in paused
    ]
    assert {EventKind.PAUSE, EventKind.RESUME} <= {f["event"] for f in sent}

    # The cyclic state frame ran through the whole run and ended saying so.
    assert len(states) >= 2
    assert states[-1]["event"] == EventKind.END and not states[-1]["flags"] & 0x01


def _before(robot: list[dict], event: dict) -> str:
    """The state of the robot event just before ``event``."""
    index = next(i for i, e in enumerate(robot) if e is event)
    return robot[index - 1]["state"] if index else ""
