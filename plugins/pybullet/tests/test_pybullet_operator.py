"""The ``pybullet-operator`` sensor in closed loop with the pybullet robot and the QC task."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest
from reachflow_pybullet.operator import PyBulletOperator

from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.workcell import load_workcell

SIM_WORKCELL = Path(__file__).resolve().parents[3] / "workcells" / "quality-control-sim.yaml"
JITTER_M = 0.015


def short_workcell(folder: Path, seed: int = 0, extra: str = "") -> Path:
    """The sim workcell cut to 20 s, its library and outputs inside ``folder``."""
    text = SIM_WORKCELL.read_text()
    sensor = "sensor: {type: pybullet-operator, duration_s: 180, seed: 0}"
    assert sensor in text
    text = text.replace(
        sensor, f"sensor: {{type: pybullet-operator, duration_s: 20, seed: {seed}, "
        f"jitter_m: {JITTER_M}{extra}}}"
    )
    text = text.replace("../out/sim/motions.npz", "motions.npz")
    text = text[: text.index("outputs:")]
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "sim.yaml"
    path.write_text(text)
    return path


def run(
    folder: Path, seed: int = 0, extra: str = ""
) -> tuple[list[dict], list[tuple[float, Any]], dict]:
    """Run it; returns the events, the samples reachflow saw, and the truth at sample times."""
    seen: list[tuple[float, Any]] = []
    truth: dict[float, np.ndarray] = {}
    original_samples, original_hand_at = PyBulletOperator.samples, PyBulletOperator.hand_at

    def samples(self: PyBulletOperator):  # type: ignore[no-untyped-def]
        for sample in original_samples(self):
            seen.append((sample.t, sample.position))
            yield sample

    def hand_at(self: PyBulletOperator, t: float) -> np.ndarray:
        position = original_hand_at(self, t)
        truth[t] = position.copy()
        return position

    host = load_host()
    log = folder / "events.jsonl"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(PyBulletOperator, "samples", samples)
        patch.setattr(PyBulletOperator, "hand_at", hand_at)
        Run(load_workcell(short_workcell(folder, seed, extra), host), host,
            RunOptions(event_logs=[log])).execute()
    events = [json.loads(line) for line in log.read_text().splitlines()]
    return events, seen, truth


@pytest.fixture(scope="module")
def first(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[dict], list, dict]:
    return run(tmp_path_factory.mktemp("first"))


def test_the_sim_workcell_validates() -> None:
    workcell = load_workcell(SIM_WORKCELL, load_host())
    assert workcell.sensor.type == "pybullet-operator" and workcell.robot.type == "pybullet"


def test_a_short_run_completes_with_valid_events_and_contacts(first: tuple) -> None:
    events, _, _ = first
    schema = json.loads(
        resources.files("reachflow").joinpath("schemas/events.schema.json").read_text()
    )
    validator = jsonschema.Draft202012Validator(schema)
    for event in events:
        validator.validate(event)
    summary = events[-1]
    assert summary["type"] == "summary" and summary["ended_by"] == "data ended"
    assert 19.0 < summary["t"] <= 20.0
    assert "contacts" in summary and summary["contacts"] >= 0
    # The hand was in the scene the whole time, so a closest distance was measured.
    assert summary["min_distance_m"] is not None


def test_a_polite_operator_reaches_an_in_slot_only_after_the_robot_put_a_product_there(
    tmp_path: Path,
) -> None:
    events, _, truth = run(tmp_path, extra=", impatience: 0")
    workcell = load_workcell(SIM_WORKCELL, load_host())
    in_areas = {"qc1_in": workcell.areas["QC1_in"], "qc2_in": workcell.areas["QC2_in"]}
    # The robot's first fill ends with it idle at an in slot: "finished product_in->qc1_in".
    filled = min(
        e["t"] for e in events
        if e["type"] == "robot" and e["state"] == "idle"
        and e["reason"].startswith("finished") and e["reason"].endswith(("qc1_in", "qc2_in"))
    )
    times = sorted(truth)
    inside = [t for t in times if any(a.contains(tuple(truth[t])) for a in in_areas.values())]
    assert inside, "the operator never reached into an in slot"
    assert inside[0] >= filled  # the product was there before the hand came for it
    # The supervisor learnt it from the observed track: the operator's take signal.
    assert any(e["type"] == "area" and e["area"] in ("QC1_in", "QC2_in") for e in events)


def test_samples_are_noisy_observations_never_the_truth(first: tuple) -> None:
    _, seen, truth = first
    valid = [(t, np.array(p)) for t, p in seen if p is not None]
    lost = [t for t, p in seen if p is None]
    assert lost, "a Kinect-like sensor loses the hand now and then"
    residuals = np.array([p - truth[t] for t, p in valid])
    assert np.all(np.any(residuals != 0.0, axis=1))
    ordinary = residuals[np.linalg.norm(residuals, axis=1) < 0.1]  # outliers apart
    assert len(ordinary) > 0.9 * len(valid)
    assert np.allclose(ordinary.std(axis=0), JITTER_M, rtol=0.2)
    intervals = np.diff([t for t, _ in seen])
    assert intervals.min() >= 1 / 30 - 1e-9 and intervals.max() <= 1 / 10 + 1e-9


def test_the_same_seed_gives_the_same_events(first: tuple, tmp_path: Path) -> None:
    events, _, _ = first
    again, _, _ = run(tmp_path / "again")
    assert again == events
    other, _, _ = run(tmp_path / "other", seed=1)
    assert other != events


def test_an_absent_operator_rests_in_neutral_and_never_signals(tmp_path: Path) -> None:
    events, _, truth = run(tmp_path, extra=", absent: true")
    neutral = load_workcell(SIM_WORKCELL, load_host()).areas["N"]
    assert truth and all(neutral.contains(tuple(p)) for p in truth.values())
    summary = events[-1]
    # Nobody takes a product, so every product the robot moves is a direct pass... except
    # the first two, which fill the stations and stay there.
    assert summary["products_inspected"] == 0
    assert summary["tasks_completed"] == summary["direct_passes"] >= 1


def test_impatience_must_be_a_probability(tmp_path: Path) -> None:
    from reachflow.workcell.errors import WorkcellInvalid

    with pytest.raises(WorkcellInvalid, match="impatience"):
        load_workcell(short_workcell(tmp_path, extra=", impatience: 1.5"), load_host())


def test_an_impatient_reach_into_the_robots_slot_keeps_the_robot_out_while_it_is_there(
    tmp_path: Path,
) -> None:
    # impatience 1: the operator reaches into every slot the robot is heading for. While
    # the observed hand is in an area, the robot may not move into it: a segment into it
    # that begins then (from rest at a waypoint) is stopped at the same instant. With the
    # arm's geometry it is mostly kept out earlier, wherever its path passes the slot.
    events, _, _ = run(tmp_path, extra=", impatience: 1")
    critical_map = load_workcell(SIM_WORKCELL, load_host()).critical_map
    robot_events = [e for e in events if e["type"] == "robot"]
    hand_in: str | None = None
    entered = 0.0
    robot: dict | None = None
    conflicts = 0
    for event in events:
        if event["type"] == "area":
            hand_in, entered = event["area"], event["t"]
        elif event["type"] == "robot":
            robot = event
        else:
            continue
        if robot is None or hand_in is None:
            continue
        # Kept out while the hand was there: heading into the slot, or (the arm's
        # geometry) sweeping past it on the way to another.
        conflicts += robot["reason"] == f"hand in {hand_in}"
        if critical_map.get(robot["target"]) != hand_in:
            continue
        if robot["state"] == "moving":
            # stopped when the conflict began: the segment's start, or the hand's entry
            after = next(e for e in robot_events if e["t"] >= robot["t"] and e is not robot)
            assert after["t"] == max(robot["t"], entered), (hand_in, robot, after)
            assert after["state"] in ("stopping", "paused"), (hand_in, robot, after)
            assert after["reason"] == f"hand in {hand_in}"
    assert conflicts > 0  # the operator did reach in where the robot was going
