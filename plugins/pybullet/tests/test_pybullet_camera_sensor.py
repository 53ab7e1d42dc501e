"""The whole perception path on synthetic frames: the operator seen by a simulated Kinect.

The pybullet operator with ``camera:`` renders RGB-D frames of the scene; the
colour-marker pose model finds the gloved hand, the localizer turns pixel and depth into
a workcell point. With the robot ignoring predictions (``--no-predict``), the operator's
behaviour depends only on its seed, so the camera run and a clean positions run of the
same seed see the same hand, and the areas it enters must come out the same.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from reachflow.host import load_host
from reachflow.run import Run, RunOptions
from reachflow.workcell import load_workcell

SIM_WORKCELL = Path(__file__).resolve().parents[3] / "workcells" / "quality-control-sim.yaml"
HAND_RADIUS_M = 0.045
DURATION_S = 12
# A Kinect beside the bench, 1.5 m high, looking across it (+y) and 24° down.
FRAME = "frame: {sensor_position: [0.55, -1.6, 1.5], sensor_rpy_deg: [0, 24, 90]}\n"
CLEAN = "rate_hz: [30, 30], jitter_m: 0.0, dropout: {fraction: 0.0}, outliers: {fraction: 0.0}"


def workcell_text(sensor: str, perception: str = "") -> str:
    text = SIM_WORKCELL.read_text()
    start = text.index("sensor: {type: pybullet-operator")
    end = text.index("\n", start)
    text = text[:start] + sensor + "\n" + perception + text[end + 1 :]
    text = text.replace("  library: ../out/sim/motions.npz\n", "")
    return text[: text.index("outputs:")]


def run(folder: Path, text: str) -> list[dict]:
    folder.mkdir()
    path = folder / "cell.yaml"
    path.write_text(text + "outputs:\n  - {type: event-log, path: events.jsonl, hands: true}\n")
    host = load_host()
    log = folder / "events.jsonl"
    options = RunOptions(predict=False, use_library_file=False)
    Run(load_workcell(path, host), host, options).execute()
    return [json.loads(line) for line in log.read_text().splitlines()]


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[dict], list[dict]]:
    folder = tmp_path_factory.mktemp("camera")
    common = f"duration_s: {DURATION_S}, seed: 4, hand_radius_m: {HAND_RADIUS_M}"
    camera = run(
        folder / "camera",
        workcell_text(
            f"sensor: {{type: pybullet-operator, {common}, camera: {{fps: 15}}}}",
            "pose_model: {type: colour-marker, color: [230, 20, 20]}\n"
            "localizer: {method: pinhole, fx: 525, fy: 525, cx: 319.5, cy: 239.5}\n" + FRAME,
        ),
    )
    positions = run(
        folder / "positions",
        workcell_text(f"sensor: {{type: pybullet-operator, {common}, {CLEAN}}}"),
    )
    return camera, positions


def entered(events: list[dict]) -> list[str]:
    return [e["area"] for e in events if e["type"] == "area" and e["area"] is not None]


def test_the_camera_run_sees_the_hand_in_most_frames(runs):
    camera, _ = runs
    summary = camera[-1]
    assert summary["type"] == "summary"
    # 15 frames a second for 12 s, every one processed: a replay of the simulated clock.
    assert summary["frames_processed"] == DURATION_S * 15 + 1
    assert summary["frames_dropped"] == 0
    outcomes = summary["frame_outcomes"]
    assert outcomes.get("ok", 0) >= 0.8 * summary["frames_processed"]


def test_the_camera_and_a_clean_positions_run_enter_the_same_areas(runs):
    camera, positions = runs
    assert len(entered(positions)) >= 4  # the operator did reach in these 12 s
    assert entered(camera) == entered(positions)


def test_located_hands_lie_on_the_glove_seen_from_the_sensor(runs):
    camera, positions = runs
    # The clean positions run samples the true hand centre at 30 Hz; the camera sees the
    # near surface of the sphere, one radius closer to the sensor. Compare each located
    # point with the true centre interpolated at its time.
    truth = [(e["t"], e["position"]) for e in positions if e["type"] == "hand" and e["position"]]
    seen = [(e["t"], e["position"]) for e in camera if e["type"] == "hand" and e["position"]]
    assert truth and seen
    t_true = np.array([t for t, _ in truth])
    p_true = np.array([p for _, p in truth])
    errors = []
    for t, p in seen:
        centre = np.array([np.interp(t, t_true, p_true[:, i]) for i in range(3)])
        errors.append(np.linalg.norm(np.array(p) - centre))
    errors = np.array(errors)
    # A surface point is up to one radius from the centre (a glancing view sees less).
    assert np.median(errors) == pytest.approx(HAND_RADIUS_M, abs=0.015)
    assert errors.max() < HAND_RADIUS_M + 0.03


def test_recorded_frames_replay_to_the_same_hand_positions(tmp_path):
    # `reachflow record` on the camera run saves its frames losslessly (PNG), so replaying
    # the recording through the same pose model and localizer locates the same hands.
    from reachflow.record import record

    perception = (
        "pose_model: {type: colour-marker, color: [230, 20, 20]}\n"
        "localizer: {method: pinhole}\n" + FRAME
    )
    host = load_host()
    live = tmp_path / "live.yaml"
    live.write_text(
        workcell_text(
            "sensor: {type: pybullet-operator, duration_s: 2, seed: 4, camera: {fps: 15}}",
            perception,
        )
    )
    result = record(load_workcell(live, host), host, tmp_path / "rec")
    assert (result.kind, result.count) == ("frames", 31)  # 2 s at 15 Hz, both ends

    def hands(sensor: str) -> list[tuple[float, list[float] | None]]:
        folder = tmp_path / sensor.split(",")[0].split()[-1]
        events = run(folder, workcell_text(f"sensor: {{type: {sensor}}}", perception))
        return [(e["t"], e["position"]) for e in events if e["type"] == "hand"]

    direct = hands("pybullet-operator, duration_s: 2, seed: 4, camera: {fps: 15}")
    replayed = hands(f"replay, frames: {tmp_path / 'rec'}")
    assert len(direct) == len(replayed) == 31
    for (t1, p1), (t2, p2) in zip(direct, replayed, strict=True):
        assert t2 - replayed[0][0] == pytest.approx(t1 - direct[0][0], abs=1e-6)
        assert (p1 is None) == (p2 is None)
        if p1 is not None:
            assert p2 == pytest.approx(p1, abs=1e-6)
