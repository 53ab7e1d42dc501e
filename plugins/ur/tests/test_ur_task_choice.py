"""Which task a UR workcell may have: the pendant program's, unless reachflow drives."""

from __future__ import annotations

import pytest
from ur_test_support import make_robot, workcell

from reachflow.components import ComponentError
from reachflow.workcell.model import ComponentConfig


def cell_with(task_type: str):
    return workcell(task=ComponentConfig(task_type, {}, "task"))


@pytest.mark.parametrize("mode", ["supervise", "slow"])
def test_a_reachflow_task_is_refused_where_the_pendant_program_runs(mode):
    robot, _ = make_robot({"host": "127.0.0.1", "mode": mode}, cell=cell_with("cycle"))
    expected = r"a `cycle` task would never run: use `task: \{type: pendant\}`"
    with pytest.raises(ComponentError, match=expected):
        robot.open()


def test_drive_mode_needs_a_task_that_issues_motions():
    robot, _ = make_robot({"host": "127.0.0.1", "mode": "drive"}, cell=cell_with("pendant"))
    with pytest.raises(ComponentError, match="choose a task such as cycle"):
        robot.open()
