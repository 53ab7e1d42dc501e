"""Which task a UR workcell may have: the pendant program's, unless reachflow drives.

The plugin checks it through ``reachflow_check_workcell``, so ``reachflow validate``
reports it with its line, before a run connects to anything.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from reachflow.host import load_host
from reachflow.workcell import validate_file

CELL = """\
reachflow: 1
sensor: {{type: simulated-operator}}
areas:
  N: {{center: [0.3, 0.0, 0.8], radius: 0.08, height: 0.1}}
  QC1_in: {{center: [0.7, -0.35, 0.8], radius: 0.08, height: 0.1, critical: true}}
robot: {{type: ur-rtde, host: 127.0.0.1{mode}}}
joint_states:
  home: [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
  qc1_in: [0.9, -1.2, 1.8, -2.1, -1.571, 0.0]
motions: {{out: [home, qc1_in]}}
critical_map: {{qc1_in: QC1_in}}
task: {{type: {task}}}
"""


def diagnostics(tmp_path: Path, mode: str | None, task: str) -> list[str]:
    path = tmp_path / "cell.yaml"
    path.write_text(CELL.format(mode=f", mode: {mode}" if mode else "", task=task))
    return [d.format() for d in validate_file(path, load_host())]


@pytest.mark.parametrize("mode", [None, "supervise", "slow"])
def test_a_reachflow_task_is_refused_where_the_pendant_program_runs(tmp_path, mode):
    [line] = diagnostics(tmp_path, mode, "cycle")
    assert line.startswith(f"{tmp_path / 'cell.yaml'}:12:14: task.type: mode "
                           f"{mode or 'supervise'} runs the pendant program"), line
    assert "a `cycle` task would never run: use `task: {type: pendant}`" in line


def test_drive_mode_needs_a_task_that_issues_motions(tmp_path):
    [line] = diagnostics(tmp_path, "drive", "pendant")
    assert line.startswith(f"{tmp_path / 'cell.yaml'}:12:14: task.type: mode drive")
    assert "choose a task such as cycle" in line


@pytest.mark.parametrize(("mode", "task"), [("supervise", "pendant"), ("drive", "cycle")])
def test_a_task_that_suits_the_mode_is_fine(tmp_path, mode, task):
    assert diagnostics(tmp_path, mode, task) == []
