"""The distance guard on the real PyBullet UR10: its geometry, its speed estimate, a run."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from pybullet_testing import pybullet_robot

from reachflow.cli import main
from reachflow.separation import SeparationGuard, SeparationSettings

HOME = [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
TURNED = [1.2, -1.571, 1.571, -1.571, -1.571, 0.0]
HAND_R = 0.04
SIM = Path(__file__).resolve().parents[3] / "workcells" / "quality-control-sim.yaml"


def test_the_guard_measures_the_surface_pybullet_measures_and_sees_the_arm_coming() -> None:
    with pybullet_robot({"home": HOME, "turned": TURNED}) as (robot, clock, _):
        tool = robot.tcp_world()
    # A hand 0.2 m above where the tool will be once the base (at the origin) has
    # turned by 0.5 rad of its 1.2 rad.
    c, s = np.cos(0.5), np.sin(0.5)
    ahead = np.array([c * tool[0] - s * tool[1], s * tool[0] + c * tool[1], tool[2] + 0.2])
    # A fresh robot sweeps towards that point; the guard watches it at 125 Hz.
    with pybullet_robot({"home": HOME, "turned": TURNED}) as (robot, clock, _):
        robot.add_hand(HAND_R)
        hand = (float(ahead[0]), float(ahead[1]), float(ahead[2]))
        robot.set_hand(hand)
        guard = SeparationGuard(SeparationSettings(), robot, resume_after_s=1.0,
                                hand_lost_s=0.5, now=0.0)
        standing = guard.assess(0.0, hand)
        distance, _ = robot.min_distance()
        assert standing.separation_m == pytest.approx(distance + HAND_R, abs=2e-3)
        assert standing.protective_m == pytest.approx(guard.protective_distance(1.0, 0.0))
        robot.execute("probe", ["turned"])
        approach, closing = [], []
        before = standing.separation_m
        for i in range(1, 60):
            clock.advance_to(i * 0.008)
            verdict = guard.assess(clock.now(), hand)
            approach.append(guard.approach_m_s)
            closing.append((before - verdict.separation_m) / 0.008)
            before = verdict.separation_m
            distance, _ = robot.min_distance()
            assert verdict.separation_m == pytest.approx(distance + HAND_R, abs=2e-3)
        # The arm speeds up towards the hand: v_r grows from 0 (it accelerates at the
        # limit), and it is at least the rate at which the separation closes.
        assert 0 < approach[2] < approach[20] < approach[40]
        assert approach[40] > 0.5
        for v_r, rate in zip(approach[1:], closing[1:], strict=True):
            assert v_r >= rate - 0.02


def test_guard_distance_slows_and_stops_the_simulated_ur10(tmp_path: Path, capsys) -> None:
    log = tmp_path / "guard.jsonl"
    status = main([
        "-q", "run", str(SIM), "--fresh", "--guard", "distance", "--json",
        "--set", "sensor.duration_s=40", "--set", "outputs=[]", "--events", str(log),
    ])
    assert status == 0
    summary = json.loads(capsys.readouterr().out)
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert summary["guard"] == "distance" and summary["predict"] is False
    assert summary["stops"] == 0  # predictions never pause the robot here
    speeds = [e for e in events if e["type"] == "speed"]
    assert speeds and all(0 < e["scale"] <= 1 for e in speeds)
    assert summary["slowed_s"] > 0
    held = [e for e in events if e["type"] == "robot" and e["state"] in ("stopping", "paused")]
    assert summary["guard_stops"] > 0
    assert all(e["reason"].startswith(("separation", "hand lost", "shutdown")) for e in held)
    assert summary["motions_completed"] > 0  # the guard lets the arm work
    # Each stop names the separation and the protective distance it fell below.
    stop = next(e for e in held if e["reason"].startswith("separation"))
    match = re.fullmatch(r"separation (-?[\d.]+) m < ([\d.]+) m", stop["reason"])
    assert match is not None, stop["reason"]
    assert float(match[1]) < float(match[2])


def test_guard_on_a_robot_without_geometry_is_a_located_error(tmp_path: Path, capsys) -> None:
    text = SIM.read_text().replace(
        "robot: {type: pybullet, speed: 1.0, base_position: [1.35, 0.0, 0.72]}",
        "robot: {type: kinematic, speed: 1.0}",
    ).replace("sensor: {type: pybullet-operator, duration_s: 180, seed: 0}",
              "sensor: {type: simulated-operator, seed: 0}")
    text += "guard: {type: distance, intrusion_m: 0.15}\n"
    path = tmp_path / "kinematic.yaml"
    path.write_text(text)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:" in err and ": guard: the distance guard needs the arm's geometry" in err


def test_compare_with_guard_distance_adds_a_third_column(tmp_path: Path, capsys) -> None:
    log = tmp_path / "run.jsonl"
    args = ["-q", "run", str(SIM), "--fresh", "--compare", "--guard", "distance",
            "--set", "sensor.duration_s=15", "--set", "outputs=[]", "--events", str(log)]
    assert main([*args, "--json"]) == 0
    runs = json.loads(capsys.readouterr().out)
    assert list(runs) == ["predict", "no_predict", "guard"]
    assert runs["guard"]["guard"] == "distance" and runs["guard"]["predict"] is False
    assert "guard" not in runs["no_predict"] and "guard" not in runs["predict"]
    assert runs["no_predict"]["stops"] == 0 and runs["guard"]["stops"] == 0
    # The same operator's data in all three (the operator reacts to the robot, so only
    # the start is the same: the first sample of each run).
    assert all(r["sim_s"] == runs["predict"]["sim_s"] for r in runs.values())
    for suffix in ("", "-no-predict", "-guard"):
        assert (tmp_path / f"run{suffix}.jsonl").is_file()
    assert main(args) == 0
    header = capsys.readouterr().out.splitlines()[0]
    assert header.split() == ["with", "prediction", "without", "distance", "guard"]
