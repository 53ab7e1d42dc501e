"""The output built in code: options, the robot's geometry, a slow sink, a broken one."""

from __future__ import annotations

import threading
from collections.abc import Sequence
from pathlib import Path

import pytest
from rerun_testing import read_session, rerun_output, timed, write_bench_workcell

from reachflow.api import Capsule, SimulatedClock
from reachflow.host import load_host
from reachflow.services import RobotGeometry, ServiceDirectory
from reachflow.workcell import validate_file


class FakeArm:
    """A RobotGeometry whose joints are the clock's time: a value to check per read."""

    def __init__(self, clock: SimulatedClock) -> None:
        self.clock = clock
        self.reads = 0

    def joints(self) -> Sequence[float]:
        self.reads += 1
        return [self.clock.now(), 1.0, 2.0, 3.0, 4.0, 5.0]

    def arm_capsules(self) -> Sequence[Capsule]:
        t = self.clock.now()
        upright = ((1.0, 0.0, 0.0), (1.0, 0.0, 0.5), 0.05)
        return [upright, ((1.0, 0.0, 0.5), (1.0 + t, 0.0, 0.5), 0.04)]


def hand(t: float, x: float = 0.3) -> dict:
    return {"t": t, "type": "hand", "position": [x, 0.0, 0.8], "confidence": 1.0}


def drive(output, clock: SimulatedClock, seconds: float, rate_hz: float = 30.0) -> None:
    output.open()
    output.start()
    for i in range(int(seconds * rate_hz)):
        clock.advance_to(i / rate_hz)
        output.reachflow_event(hand(i / rate_hz))
    output.close()


def test_validate_wants_a_destination_and_an_rrd_name(tmp_path: Path) -> None:
    host = load_host()
    ok = write_bench_workcell(tmp_path, outputs="  - {type: rerun, save: out/s.rrd, trail_s: 0}\n")
    assert validate_file(ok, host) == []
    none = write_bench_workcell(tmp_path, outputs="  - {type: rerun}\n", name="none.yaml")
    (message,) = [d.format() for d in validate_file(none, host)]
    assert "save: FILE.rrd, spawn: true" in message and message.startswith(f"{none}:")
    png = write_bench_workcell(tmp_path, outputs="  - {type: rerun, save: s.png}\n", name="p.yaml")
    (message,) = [d.format() for d in validate_file(png, host)]
    assert "outputs[0].save" in message and "rrd" in message


def test_the_arm_is_read_at_robot_hz_and_drawn_as_capsules(tmp_path: Path) -> None:
    clock = SimulatedClock()
    services = ServiceDirectory()
    arm = FakeArm(clock)
    services.register(RobotGeometry, arm, "robot")
    output, _ = rerun_output(tmp_path, clock, services, robot_hz=5.0)
    drive(output, clock, seconds=2.0)
    assert arm.reads == 10  # 5 a second of the run's clock, not one per sample
    session = read_session(tmp_path / "session.rrd")
    rows = session["/robot/joints"]
    assert [r["Scalars:scalars"][0] for r in rows] == pytest.approx([r["t"] for r in rows])
    assert [r["t"] for r in rows] == pytest.approx([i * 0.2 for i in range(10)], abs=0.035)
    assert {tuple(r["Scalars:scalars"][1:]) for r in rows} == {(1.0, 2.0, 3.0, 4.0, 5.0)}
    last = session["/robot/arm"][-1]
    t = last["t"]
    assert last["Capsules3D:translations"] == [pytest.approx((1.0, 0.0, 0.0)),
                                               pytest.approx((1.0, 0.0, 0.5))]
    assert last["Capsules3D:lengths"] == pytest.approx([0.5, t])
    assert last["Capsules3D:radii"] == pytest.approx([0.05, 0.04])
    # The second capsule lies along +x: the quaternion turns +z onto +x.
    x, y, z, w = last["Capsules3D:quaternions"][1]
    assert (x, z) == pytest.approx((0.0, 0.0), abs=1e-6) and y == pytest.approx(w, abs=1e-6)


def test_a_slow_sink_on_the_wall_clock_drops_counts_and_warns(tmp_path: Path) -> None:
    class WallLike(SimulatedClock):
        waits_for_wall_time = True  # what a live sensor's clock says

    clock = WallLike()
    output, emitted = rerun_output(tmp_path, clock, buffer=1)
    output.open()
    gate = threading.Event()
    write = output.scene.write
    output.scene.write = lambda batch: (gate.wait(), write(batch))
    output.start()
    for i in range(3000):
        clock.advance_to(i / 30)
        output.reachflow_event(hand(i / 30))
    output.reachflow_event({"t": 100.0, "type": "area", "area": "Q1", "left": None,
                            "left_t": None})
    dropped = output.handoff.dropped["hand"]
    assert dropped > 2000
    assert output.figures() == {"rerun_dropped": dropped}  # what the run's summary gets
    warnings = [e for e in emitted.events if e["type"] == "warning"]
    assert 1 <= len(warnings) <= 100 / 10 + 1  # the first drop, then every 10 s at most
    assert "dropped" in warnings[0]["message"]
    gate.set()
    output.close()
    session = read_session(tmp_path / "session.rrd")
    assert len(timed(session, "/hand/raw")) == 3000 - dropped
    assert session["/log"][-1]["TextLog:text"][0].startswith(f"rerun: dropped {dropped} hand")
    assert any(r["TextLog:text"] == ["hand in Q1"] for r in session["/log"])


def test_a_replay_waits_for_the_sink_and_loses_nothing(tmp_path: Path) -> None:
    clock = SimulatedClock()
    output, emitted = rerun_output(tmp_path, clock, buffer=1)
    drive(output, clock, seconds=20.0)
    assert len(timed(read_session(tmp_path / "session.rrd"), "/hand/raw")) == 600
    assert not [e for e in emitted.events if e["type"] == "warning"]


def test_close_before_open_and_twice_is_harmless(tmp_path: Path) -> None:
    output, _ = rerun_output(tmp_path, SimulatedClock())
    output.close()
    output.open()
    output.start()
    output.close()
    output.close()
    assert (tmp_path / "session.rrd").is_file()
