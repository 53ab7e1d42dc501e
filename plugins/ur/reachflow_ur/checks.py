"""What the ``ur-rtde`` robot needs of the rest of a workcell, checked at validation.

In ``supervise`` and ``slow`` mode the teach-pendant program is the task, so the
workcell's task must be the ``pendant`` task (or none): any other would issue motions
nobody executes. In ``drive`` mode reachflow moves the robot through the workcell's task,
so that task must issue motions. ``reachflow validate`` reports both with their line,
through the ``reachflow_check_workcell`` hook, before a run connects to anything.
"""

from __future__ import annotations

from reachflow.api import Workcell, WorkcellProblem

PENDANT_TASK = "pendant"
"""The task of a workcell whose robot runs its own (teach-pendant) program."""


def check_workcell(workcell: Workcell, type_name: str) -> list[WorkcellProblem]:
    """The problems of a workcell whose robot is of ``type_name`` (the ur-rtde robot)."""
    from reachflow_ur.options import UrSettings

    robot = workcell.robot
    if robot is None or robot.type != type_name:
        return []
    mode = UrSettings.from_options(robot.options).mode
    task = workcell.task.type if workcell.task is not None else None
    if mode != "drive" and task not in (None, PENDANT_TASK):
        return [WorkcellProblem(("task", "type"), (
            f"mode {mode} runs the pendant program, so a `{task}` task would never run: use "
            "`task: {type: pendant}` (where resume_after_s goes), or `mode: drive`"
        ))]
    if workcell.guard is not None and mode != "supervise":
        return [WorkcellProblem(("guard",), (
            f"the distance guard slows the arm with the speed slider, which mode {mode} "
            + ("uses as its brake" if mode == "slow" else "leaves to moveJ's own speed")
            + ": use `mode: supervise`, or drop `guard:`"
        ))]
    if mode == "drive" and task == PENDANT_TASK:
        return [WorkcellProblem(("task", "type"), (
            "mode drive moves the robot through the workcell's task, but the task is "
            "`pendant` (the pendant program's): choose a task such as cycle, or mode supervise"
        ))]
    return []
