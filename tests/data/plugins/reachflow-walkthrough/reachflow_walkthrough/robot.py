# reachflow_walkthrough/robot.py
"""Robot type ``walk-robot``: a robot without hardware whose every move takes ``segment_s``.

It shows the backend contract with the least code: moves run on timers of the run's
clock (so a replay gives the same events at any speed), every change is reported with
``notify``, a pause decelerates (``stopping``, then ``paused``) and a resume continues
to the same target. It has no link to lose; docs/plugins.md says what a backend with
one must do.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from reachflow.api import (
    ComponentContext,
    ComponentError,
    Robot,
    RobotStatus,
    Settings,
    Timer,
    option,
)


class WalkRobot(Robot):
    """Each waypoint is ``segment_s`` away; a pause takes ``stop_s`` to come to rest."""

    type_name = "walk-robot"
    description = "A robot without hardware: every waypoint is segment_s away (example)."

    class Settings(Settings):
        segment_s: float = option(
            1.0, exclusive_minimum=0, description="Seconds from one joint state to the next."
        )
        stop_s: float = option(
            0.2, minimum=0, description="Seconds a pause takes before the robot stands still."
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self._state = "idle"
        self._motion: str | None = None
        self._waypoints: list[str] = []
        """Joint states still to reach; the first is the current target."""
        self._at: str | None = None
        self._left_s = 0.0
        """Time still needed to reach the current target."""
        self._since = 0.0
        self._timer: Timer | None = None
        self._reported: RobotStatus | None = None
        self.pauses = 0

    def open(self) -> None:
        if not self.context.workcell.joint_states:
            raise ComponentError("walk-robot needs joint states: add `joint_states:`")

    def stop(self) -> None:
        self._cancel()

    # ------------------------------------------------------------------ commands

    def execute(self, motion: str, waypoints: Sequence[str]) -> None:
        if self._state != "idle":
            raise RuntimeError(f"execute() needs an idle robot; it is {self._state}")
        known = self.context.workcell.joint_states
        unknown = [name for name in waypoints if name not in known]
        if not waypoints or unknown:
            raise ComponentError(f"motion {motion!r}: no waypoints, or unknown ones {unknown}")
        path = list(waypoints)
        while len(path) > 1 and path[0] == self._at:
            path.pop(0)  # already there: head for the first waypoint it is not at
        self._motion, self._waypoints = motion, path
        self._state = "moving"
        self._go(self.settings.segment_s)  # arrives on a timer, never inside execute()
        self._report()

    def pause(self) -> None:
        if self._state != "moving":
            return
        self._cancel()
        self._left_s -= self.context.clock.now() - self._since
        self._state = "stopping"
        self.pauses += 1
        self._timer = self.context.clock.call_later(self.settings.stop_s, self._stopped)
        self._report()

    def resume(self) -> None:
        if self._state not in ("stopping", "paused"):
            return
        self._cancel()
        self._state = "moving"
        self._go(self._left_s)  # the same target, for the time that was left
        self._report()

    def status(self) -> RobotStatus:
        if self._state == "idle":
            return RobotStatus("idle", reason=f"at {self._at}" if self._at else "")
        return RobotStatus(self._state, self._waypoints[0], self._motion)

    def figures(self) -> dict[str, Any]:
        return {"walk_robot_pauses": self.pauses}

    # ------------------------------------------------------------------ timers

    def _go(self, seconds: float) -> None:
        self._left_s, self._since = seconds, self.context.clock.now()
        self._timer = self.context.clock.call_later(max(seconds, 0.0), self._arrived)

    def _arrived(self) -> None:
        self._timer = None
        self._at = self._waypoints.pop(0)
        if self._waypoints:
            self._go(self.settings.segment_s)
        else:
            self._state, self._motion = "idle", None
        self._report()

    def _stopped(self) -> None:
        self._timer = None
        self._state = "paused"
        self._report()

    def _cancel(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _report(self) -> None:
        """Tell the supervisor about every change, and only about changes."""
        status = self.status()
        if status != self._reported:
            self._reported = status
            self.notify(status)
