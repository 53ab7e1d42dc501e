"""The plain cycle task: play the workcell's robot motions in order, again and again."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from reachflow.builtins.tasks.references import unknown_name
from reachflow.components import ComponentContext, ComponentError, MotionRequest, Task
from reachflow.settings import Settings, option

_TIME_EPS = 1e-9


class CycleTask(Task):
    """Plays ``motions`` in order; with ``repeat`` it starts over after the last one.

    The dispatcher calls :meth:`next_motion` only once the motion it returned last has
    completed, so each call first counts that motion as done.
    """

    type_name = "cycle"
    description = "Plays the workcell's robot motions in order, over and over (or once)."

    class Settings(Settings):
        motions: tuple[str, ...] | None = option(
            None,
            min_items=1,
            description="Names of workcell motions to play, in order; default all of "
            "them in file order.",
        )
        repeat: bool = option(
            True, description="Start over after the last motion (false: play the list once)."
        )
        dwell_s: float = option(
            0.0,
            minimum=0,
            description="Seconds the robot rests after each motion before the next.",
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self._names: list[str] = []
        self._index = 0
        self._outstanding = False
        self._finished = False
        self._rested_from: float | None = None
        self._completed = 0
        self._cycles = 0

    def open(self) -> None:
        motions = self.context.workcell.motions
        if not motions:
            raise ComponentError(
                "the cycle task needs robot motions: add `motions:` to the workcell"
            )
        names = list(self.settings.motions or motions)
        for i, name in enumerate(names):
            if name not in motions:
                raise ComponentError(unknown_name(f"motions[{i}]", name, "motion", motions))
        self._names = names
        if self.settings.dwell_s > 0:
            # The dispatcher asks again after poll_s: asking exactly when the rest is over
            # makes the dwell exact instead of rounded up to the default poll.
            self.poll_s = self.settings.dwell_s

    def next_motion(self, now: float) -> MotionRequest | None:
        if self._outstanding:
            self._outstanding = False
            self._completed += 1
            self._rested_from = now
            self._index += 1
            if self._index == len(self._names):
                self._index = 0
                self._cycles += 1
                self._finished = not self.settings.repeat
        if self._finished:
            return None
        resting = self._rested_from is not None and now - self._rested_from < (
            self.settings.dwell_s - _TIME_EPS
        )
        if resting:
            return None
        name = self._names[self._index]
        self._outstanding = True
        return MotionRequest(
            name=name,
            waypoints=tuple(self.context.workcell.motions[name]),
            purpose=f"cycle: {name}",
        )

    def figures(self) -> dict[str, Any]:
        return {"motions_completed": self._completed, "cycles": self._cycles}
