"""The ``pendant`` task: the robot's own program decides what it does.

For a robot whose task is a teach-pendant program (a UR in ``supervise`` or ``slow``
mode), reachflow issues no motions: it only pauses and resumes what the robot is doing.
This task exists so that such a workcell still has one place for the dispatcher's
settings (``resume_after_s``), the same place as every other workcell.
"""

from __future__ import annotations

from reachflow.components import MotionRequest, Task


class PendantTask(Task):
    type_name = "pendant"
    description = "The robot's own (teach-pendant) program runs the task; reachflow only pauses it."
    poll_s = 1.0

    def next_motion(self, now: float) -> MotionRequest | None:
        """Never a motion: the robot's program moves it, the backend reports where to."""
        return None
