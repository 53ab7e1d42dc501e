"""Reaction latency of the ur-rtde robot: from a prediction event to ``pause`` on the wire.

A fake UR controller runs as a separate process on loopback (the ur plugin's
``reachflow_ur.fake``); its pendant program heads for ``qc1_in``. Each round publishes
a ``prediction`` naming ``QC1_in`` on the run's event bus; the real dispatcher pauses
the real ``ur-rtde`` robot, which writes ``pause`` to the Dashboard socket. The fake
stamps every line it receives with ``time.monotonic_ns()`` (one clock for all processes
on Linux), so the figure is *prediction event -> command received by the controller*:
in-process work plus loopback transport. Goal: <= 1 ms.

Reference: the same measurement for a line written on a plain socket to the same
server (``robotmode``), i.e. transport and the fake's own receive path alone.

Run: ``python benchmarks/bench_ur_latency.py [--rounds N]`` (needs plugins/ur installed;
``make bench`` runs every benchmark).
"""

from __future__ import annotations

import argparse
import socket
import statistics
import sys
import time

ROUNDS = 200


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    index = min(len(ordered) - 1, max(0, round(q / 100 * (len(ordered) - 1))))
    return ordered[index]


def describe(label: str, values_us: list[float]) -> str:
    return (
        f"{label:<50} p50 {percentile(values_us, 50):7.1f} us   p99 "
        f"{percentile(values_us, 99):7.1f} us   max {max(values_us):7.1f} us   "
        f"(n={len(values_us)})"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=ROUNDS)
    args = parser.parse_args(argv)
    try:
        from reachflow_ur.fake.process import FakeController
    except ImportError:
        print("skipped: the ur plugin is not installed (pip install -e plugins/ur)")
        return 0

    from reachflow_ur.robot import UrRobot

    from reachflow.clock import WallClock
    from reachflow.components import ComponentContext
    from reachflow.events import EventBus
    from reachflow.supervisor import RobotSupervisor
    from reachflow.workcell.model import ComponentConfig, TrackingConfig, Workcell

    home = [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
    qc1_in = [0.6, -1.2, 1.8, -2.1, -1.571, 0.0]
    config = {
        "q": qc1_in,
        "program": {"waypoints": [qc1_in], "targets": [1], "register": 12, "autoplay": True,
                    "pause_decel_s": 0.005},
    }
    cell = Workcell(
        path=None, name="bench-ur", sensor=ComponentConfig("replay", {}, "sensor"), areas={},
        joint_states={"home": tuple(home), "qc1_in": tuple(qc1_in)},
        critical_map={"qc1_in": "QC1_in"}, resume_after_s=0.01,
        tracking=TrackingConfig(hand_lost_s=1e9),  # no hand data here: no perception holds
    )
    clock = WallClock()
    bus = EventBus(clock)
    robot = UrRobot({"host": "127.0.0.1", "target_register": 12, "poll_s": 0.002},
                    ComponentContext(cell, clock, bus.emit, "robot"))
    dispatcher = RobotSupervisor(cell, robot, None, clock, bus.emit)
    bus.subscribe(dispatcher.observe)

    def run_until(predicate, timeout_s: float = 2.0) -> bool:
        end = clock.now() + timeout_s
        while clock.now() < end:
            if predicate():
                return True
            clock.advance_to(clock.now() + 0.001)
        return predicate()

    in_process_us: list[float] = []
    end_to_end_us: list[float] = []
    reference_us: list[float] = []
    with FakeController(config) as fake:
        robot.open()
        try:
            robot.start()
            dispatcher.start()
            for _ in range(args.rounds):
                if not run_until(lambda: robot.status().state == "moving"):
                    print("the robot did not resume; stopping early", file=sys.stderr)
                    break
                t0 = time.monotonic_ns()
                bus.emit("prediction", origin="N", target="QC1_in", scores={"QC1_in": 0.97})
                t1 = time.monotonic_ns()
                arrived = fake.wait_for_command("pause", t0, 2.0)
                if arrived is None:
                    print("no pause arrived; stopping early", file=sys.stderr)
                    break
                in_process_us.append((t1 - t0) / 1e3)
                end_to_end_us.append((arrived - t0) / 1e3)
                bus.emit("prediction", origin="N", target=None, scores={})
            dispatcher.shutdown("benchmark over")
        finally:
            robot.stop()
            robot.close()

        with socket.create_connection(("127.0.0.1", 29999), timeout=2.0) as sock:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            stream = sock.makefile("r", encoding="utf-8")
            stream.readline()  # banner
            for _ in range(args.rounds):
                t0 = time.monotonic_ns()
                sock.sendall(b"robotmode\n")
                arrived = fake.wait_for_command("robotmode", t0, 2.0)
                stream.readline()
                if arrived is not None:
                    reference_us.append((arrived - t0) / 1e3)

    if not end_to_end_us or not reference_us:
        print("no measurements")
        return 1
    print(describe("prediction event -> pause sent (in process)", in_process_us))
    print(describe("prediction event -> pause at the controller", end_to_end_us))
    print(describe("reference: plain socket send -> at the controller", reference_us))
    overhead = statistics.median(end_to_end_us) - statistics.median(reference_us)
    goal = "meets" if percentile(end_to_end_us, 99) <= 1000 else "misses"
    print(f"median overhead over the plain socket: {overhead:.1f} us; "
          f"p99 {goal} the 1 ms goal")
    return 0


if __name__ == "__main__":
    sys.exit(main())
