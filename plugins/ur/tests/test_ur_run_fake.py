"""``reachflow run`` end to end with the ur-rtde robot: a positions replay in real time,
the fake controller's pendant program, and the event log the user reads."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
from ur_test_support import HOME, QC1_IN, program, start_fake

from reachflow.cli import main

pytestmark = pytest.mark.xdist_group("ur-fake-controller")

EVENTS_SCHEMA = Path(__file__).resolve().parents[3] / "schemas" / "events.schema.json"

CELL = """\
reachflow: 1
name: ur-run
sensor: {type: replay, positions: session.csv, realtime: true}
areas:
  N:      {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  QC1_in: {center: [0.70, -0.35, 0.80], radius: 0.08, height: 0.10, critical: true}
prediction: {learn: frozen, options: {novel_targets: false}}   # only the hand in the area pauses
robot: {type: ur-rtde, host: 127.0.0.1, target_register: 12}
joint_states:
  home:   [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  qc1_in: [0.6, -1.2, 1.8, -2.1, -1.571, 0.0]
critical_map: {qc1_in: QC1_in}
"""


def session() -> str:
    """At N for 0.2 s, 0.5 s to QC1_in, 0.4 s inside it; 30 Hz."""
    rows, t, dt = ["t,x,y,z"], 0.0, 1 / 30
    for _ in range(6):
        rows.append(f"{t:.4f},0.3,0.0,0.8")
        t += dt
    for i in range(1, 16):
        s = i / 15
        rows.append(f"{t:.4f},{0.3 + 0.4 * s:.4f},{-0.35 * s:.4f},0.8")
        t += dt
    for _ in range(12):
        rows.append(f"{t:.4f},0.7,-0.35,0.8")
        t += dt
    return "\n".join(rows) + "\n"


def test_the_hand_in_the_robots_target_area_pauses_the_pendant_program(
    fake_controller, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    shuttle = program([QC1_IN, HOME], targets=[1, 0], register=12, autoplay=True,
                      speed_rad_s=0.2, dwell_s=0.5)  # slow: still heading for qc1_in at the end
    fake = start_fake(fake_controller, {"q": list(HOME), "program": shuttle})
    (tmp_path / "cell.yaml").write_text(CELL)
    (tmp_path / "session.csv").write_text(session())
    events_path = tmp_path / "events.jsonl"
    assert main(["run", str(tmp_path / "cell.yaml"), "--events", str(events_path)]) == 0, (
        capsys.readouterr().err
    )
    events = [json.loads(line) for line in events_path.read_text().splitlines()]
    validator = jsonschema.Draft202012Validator(json.loads(EVENTS_SCHEMA.read_text()))
    assert all(validator.is_valid(e) for e in events)
    robot = [(e["state"], e["target"], e["reason"]) for e in events if e["type"] == "robot"]
    assert robot[0] == ("moving", "qc1_in", "pendant program")
    assert ("stopping", "qc1_in", "hand in QC1_in") in robot
    assert robot[-1] == ("paused", "qc1_in", "hand in QC1_in")
    entered = next(e["t"] for e in events if e["type"] == "area" and e["area"] == "QC1_in")
    stopping = next(e["t"] for e in events if e["type"] == "robot" and e["state"] == "stopping")
    assert stopping == pytest.approx(entered, abs=0.01)
    assert [c for _, c in fake.commands() if c in ("pause", "play")] == ["pause"]
    assert events[-1]["type"] == "summary" and events[-1]["stops"] == 1
    assert fake.steer("programState").startswith("PAUSED")  # left paused at the end
