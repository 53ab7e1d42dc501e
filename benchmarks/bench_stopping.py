"""Stopping time and distance of the simulated UR10 when it pauses from full speed.

The distance guard (reachflow/separation.py, docs/safeguard.md) needs the robot's
stopping time T_s and stopping distance B. They are measured here on the robot the
default demo runs (``workcells/quality-control-sim.yaml``: the ``pybullet`` UR10 at speed
1.0, its joint limits and the kinematic profile's deceleration): for every segment of
every motion of the workcell, the robot is paused at instants along the segment, and
the time to standstill and the path travelled meanwhile are measured, for the tool
centre point and for the fastest point of the arm (every capsule end of the model). The
worst case over all pauses is what the guard defaults to.

    .venv/bin/python benchmarks/bench_stopping.py [--workcell FILE] [--json]

A measurement, no asserts. It prints the worst cases and, for comparison, the braking
figures Universal Robots publishes for the UR10 (quoted from memory, see
docs/safeguard.md).
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np

SIM_WORKCELL = Path(__file__).resolve().parents[1] / "workcells" / "quality-control-sim.yaml"
PAUSES_PER_SEGMENT = 24
"""Pause instants spread over each segment's travel time (the worst is near peak speed)."""
TRACE_S = 0.002
"""Positions are sampled this often during a stop to integrate the path travelled."""


def arm_points(robot: Any) -> np.ndarray:
    """Every capsule end of the arm now, workcell frame (n×3), and the TCP last."""
    points = [p for start, end, _ in robot.arm_capsules() for p in (start, end)]
    points.append(tuple(robot.tcp_world()))
    return np.asarray(points, dtype=float)


def measure(workcell_path: Path) -> dict[str, Any]:
    from reachflow_pybullet import PyBulletRobot

    from reachflow.host import load_host
    from reachflow.workcell import load_workcell

    workcell = load_workcell(workcell_path, load_host())
    assert workcell.robot is not None
    segments: list[tuple[str, str, str]] = []
    for name, waypoints in workcell.motions.items():
        for a, b in itertools.pairwise(waypoints):
            segments.append((name, a, b))
    worst: dict[str, Any] = {"time_s": 0.0, "tcp_m": 0.0, "arm_m": 0.0}
    records = []
    for motion, a, b in dict.fromkeys(segments):
        robot, _ = _started_robot(workcell, PyBulletRobot, a)
        try:
            robot.execute("probe", [b])
            travel = robot._profile.end_t  # a benchmark may look inside
            robot.pause()
        finally:
            robot.stop()
            robot.close()
        for i in range(1, PAUSES_PER_SEGMENT):
            at = travel * i / PAUSES_PER_SEGMENT
            record = _pause_once(workcell, PyBulletRobot, a, b, at)
            record.update(motion=motion, segment=f"{a}->{b}", paused_at_s=round(at, 3))
            records.append(record)
            for key in ("time_s", "tcp_m", "arm_m"):
                if record[key] > worst[key]:
                    worst[key] = record[key]
                    worst[f"{key}_at"] = f"{a}->{b} paused {at:.2f} s in"
    speed = max(records, key=lambda r: r["arm_speed_m_s"])
    return {"worst": worst, "fastest_arm_point_m_s": speed["arm_speed_m_s"],
            "fastest_tcp_m_s": max(r["tcp_speed_m_s"] for r in records),
            "pauses": len(records)}


def _started_robot(workcell: Any, cls: Any, start: str) -> tuple[Any, Any]:
    """The workcell's robot (of type ``cls``) opened and started at joint state
    ``start``, on a simulated clock of its own: (robot, clock)."""
    from reachflow.clock import SimulatedClock
    from reachflow.components import ComponentContext

    clock = SimulatedClock()
    context = ComponentContext(workcell, clock, lambda type, **f: f, "robot")
    robot = cls({**workcell.robot.options, "start": start}, context)
    robot.open()
    robot.start()
    return robot, clock


def _pause_once(workcell: Any, cls: Any, a: str, b: str, at: float) -> dict[str, Any]:
    robot, clock = _started_robot(workcell, cls, a)
    try:
        robot.execute("probe", [b])
        clock.advance_to(at - TRACE_S)
        before = arm_points(robot)
        clock.advance_to(at)
        points = arm_points(robot)
        speeds = np.linalg.norm(points - before, axis=1) / TRACE_S
        robot.pause()
        travelled = np.zeros(len(points))
        t = at
        while robot.status().state == "stopping" and t < at + 5.0:
            t += TRACE_S
            clock.advance_to(t)
            now = arm_points(robot)
            travelled += np.linalg.norm(now - points, axis=1)
            points = now
        stopped = robot._profile.end_t if robot._profile is not None else t
        return {
            "time_s": round(stopped - at, 4),
            "tcp_m": round(float(travelled[-1]), 4),
            "arm_m": round(float(travelled.max()), 4),
            "tcp_speed_m_s": round(float(speeds[-1]), 3),
            "arm_speed_m_s": round(float(speeds.max()), 3),
        }
    finally:
        robot.stop()
        robot.close()


UR10_PUBLISHED = (
    "UR10 (CB3) user manual, stopping distance and time at maximum speed, payload and "
    "reach, QUOTED FROM MEMORY (not verified here): category 0 stops of joints 0-2 take "
    "roughly 0.3-1.0 s and 0.2-0.9 rad (joint 0, the base, the longest); category 1 and 2 "
    "stops are of the same order or somewhat longer because they brake along the path."
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workcell", type=Path, default=SIM_WORKCELL)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    result = measure(args.workcell)
    if args.json:
        print(json.dumps(result, indent=2))
        return
    worst = result["worst"]
    print(f"pauses measured: {result['pauses']} (every segment of every motion of "
          f"{args.workcell.name})")
    print(f"stopping time T_s, worst:                {worst['time_s']:.3f} s  "
          f"({worst['time_s_at']})")
    print(f"stopping distance B, TCP, worst:         {worst['tcp_m']:.3f} m  "
          f"({worst['tcp_m_at']})")
    print(f"stopping distance B, fastest arm point:  {worst['arm_m']:.3f} m  "
          f"({worst['arm_m_at']})")
    print(f"fastest TCP speed at a pause:            {result['fastest_tcp_m_s']:.2f} m/s")
    print(f"fastest arm point speed at a pause:      {result['fastest_arm_point_m_s']:.2f} m/s")
    print(f"published, for comparison: {UR10_PUBLISHED}")


if __name__ == "__main__":
    main()
