"""``reachflow teach joints`` end to end: the command line, the fake controller's RTDE
stream, and a workcell file whose comments and layout must survive."""

from __future__ import annotations

from pathlib import Path

import pytest
from ur_test_support import HOME, QC1_IN, program, start_fake

from reachflow.cli import main

pytestmark = pytest.mark.xdist_group("ur-fake-controller")

CELL = """\
# Bench 3, taught 2024-05-02
reachflow: 1
name: bench-3

robot: {type: ur-rtde, host: 127.0.0.1}   # the CB3 in bench 3
joint_states:             # radians
  home:     [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]   # rest
  qc1_in:   [0.6, -1.2, 1.8, -2.1, -1.571, 0.0]
critical_map:
  qc1_in: QC1_in          # reaches into the QC1 slot
"""
FREEDRIVE_POSE = [0.4321, -1.3, 1.9, -2.2, -1.5, 0.1234]


def test_teach_reads_the_arm_and_writes_only_the_new_entry(
    fake_controller, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fake = start_fake(fake_controller, {"q": list(HOME)})
    assert fake.steer("fake q " + " ".join(map(str, FREEDRIVE_POSE))) == "ok"
    path = tmp_path / "bench.yaml"
    path.write_text(CELL)
    assert main(["teach", "joints", str(path), "qc2_in", "--yes"]) == 0
    written = "  qc2_in: [0.4321, -1.3, 1.9, -2.2, -1.5, 0.1234]"
    assert path.read_text() == CELL.replace(
        "  qc1_in:   [0.6, -1.2, 1.8, -2.1, -1.571, 0.0]\n",
        "  qc1_in:   [0.6, -1.2, 1.8, -2.1, -1.571, 0.0]\n" + written + "\n",
    )
    out = capsys.readouterr().out
    assert "read from 127.0.0.1" in out and f"wrote joint_states.qc2_in to {path}" in out


def test_teach_refuses_while_a_program_moves_the_arm(
    fake_controller, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    start_fake(fake_controller, {"q": list(HOME),
                                 "program": program([QC1_IN, HOME], autoplay=True)})
    path = tmp_path / "bench.yaml"
    text = CELL.replace("host: 127.0.0.1", "host: 192.0.2.1")  # --host wins over the file
    path.write_text(text)
    assert main(["teach", "joints", str(path), "qc2_in", "--yes", "--host", "127.0.0.1"]) == 1
    assert "a program is playing" in capsys.readouterr().err
    assert path.read_text() == text
