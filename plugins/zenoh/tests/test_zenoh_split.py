"""A workcell split over Zenoh on loopback: ``reachflow publish`` of a positions replay
in one process, a run with the ``zenoh`` sensor in another. Real sessions, real TCP."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from zenoh_testing import (
    bench,
    events,
    finish,
    free_port,
    locator,
    start,
    still_hand,
    summary,
    variant,
    wait_until,
)


@pytest.fixture(scope="module")
def workcell(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return bench(tmp_path_factory.mktemp("split"))


@pytest.fixture(scope="module")
def one_process(workcell: Path) -> Path:
    log = workcell.with_name("one.jsonl")
    code, _, err = finish(start("run", str(workcell), "--events", str(log)))
    assert code == 0, err
    return log


def test_a_split_replay_gives_the_one_process_events(workcell: Path, one_process: Path) -> None:
    port = free_port()
    receiver = variant(
        workcell, "receiver.yaml", sensor=f'{{type: zenoh, listen: ["{locator(port)}"]}}'
    )
    log = workcell.with_name("split.jsonl")
    run = start("run", str(receiver), "--events", str(log))
    published = start("publish", str(workcell), "--connect", locator(port))
    code, out, err = finish(published)
    assert code == 0, err
    assert "published" in out and "reachflow/zenoh-bench/hand" in out
    code, _, err = finish(run)
    assert code == 0, err

    expected, got = events(one_process), events(log)
    assert len(expected) > 20  # the session has reaches, predictions and stops to compare
    assert {e["type"] for e in expected} == {"area", "motion", "prediction", "robot"}
    assert got == expected
    split, alone = summary(log), summary(one_process)
    assert split["zenoh_samples"] == alone["samples"] == split["samples"]
    assert split["zenoh_missing"] == 0 and split["zenoh_end"] is True
    assert split["ended_by"] == "data ended"


@pytest.mark.parametrize("clock", ["auto", "wall"])
def test_the_publisher_killed_mid_run_pauses_the_robot_and_samples_returning_resume_it(
    workcell: Path, clock: str,
) -> None:
    """auto: the receiver follows the paced replay's simulated time, and moves with the
    wall clock once the key falls silent; wall: a live receiver, as for a Kinect."""
    port = free_port()
    paced = variant(
        workcell, "paced.yaml",
        sensor="{type: replay, positions: session.csv, realtime: true}",
    )
    receiver = variant(
        workcell, "receiver-kill.yaml",
        sensor=f'{{type: zenoh, listen: ["{locator(port)}"], silence_s: 0.5, clock: {clock}}}',
    )
    log = workcell.with_name(f"killed-{clock}.jsonl")
    run = start("run", str(receiver), "--events", str(log))
    first = start("publish", str(paced), "--connect", locator(port))
    # Kill it once the receiving run has a robot that moves (its partial log shows it).
    partial = workcell.parent

    def robot_moving() -> bool:
        for path in partial.glob(f"{log.name}.*.partial"):
            if '"state":"moving"' in path.read_text():
                return True
        return False

    wait_until(robot_moving, "the receiving run's robot moving", timeout=90)
    first.kill()
    first.wait()
    # Publishing again: samples return (a replay from t=0: time must not run back).
    still_hand(workcell.with_name("back.csv"))
    back = variant(workcell, f"back-{clock}.yaml", sensor="{type: replay, positions: back.csv}")
    second = start("publish", str(back), "--connect", locator(port))
    code, _, err = finish(second)
    assert code == 0, err
    code, _, err = finish(run)
    assert code == 0, err

    log_events = events(log, ("sensor", "robot", "summary"))
    kinds = [(e["type"], e.get("status")) for e in log_events]
    lost = kinds.index(("sensor", "lost"))
    recovered = kinds.index(("sensor", "recovered"))
    assert lost < recovered
    assert "reachflow/zenoh-bench/hand" in log_events[lost]["message"]
    held = [
        e for e in log_events[lost:recovered]
        if e["type"] == "robot" and e["reason"].startswith("perception lost")
        and e["state"] in ("paused", "stopping", "waiting")
    ]
    assert held, json.dumps(log_events[lost:recovered], indent=1)
    times = [e["t"] for e in events(log, ("hand", "robot", "area", "sensor", "summary"))]
    assert times == sorted(times)
    end = log_events[-1]
    assert end["type"] == "summary" and end["ended_by"] == "data ended"
    assert end["perception_stops"] >= 1 and end["zenoh_lost_periods"] >= 1
