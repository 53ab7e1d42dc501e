"""What the log and the summary say about the robot: ``robot`` events and time per state.

The supervisor decides; this only reports. A ``robot`` event is emitted when what the
log would show (state, target, reason) changes, and the time between two such events
is added to the state shown, so ``paused_s`` and ``idle_s`` add up to the run.
"""

from __future__ import annotations

from typing import Any

from reachflow.components import EmitFn

ROBOT_STATES = ("idle", "moving", "stopping", "paused", "waiting", "lost")
"""Values of a ``robot`` event's ``state``; ``waiting`` is the supervisor's own: a motion
that may not start yet."""


class RobotReport:
    """Emits ``robot`` events and accumulates the robot's figures for the summary."""

    def __init__(self, emit: EmitFn, now: float) -> None:
        self._emit = emit
        self.shown: tuple[str, str | None, str] | None = None
        """(state, target, reason) of the last ``robot`` event."""
        self._shown_since = now
        self._durations = dict.fromkeys(ROBOT_STATES, 0.0)
        self.stops = 0
        """Pauses for the operator (a reach, a hand in the area)."""
        self.perception_stops = 0
        """Pauses for missing hand data."""
        self.waits = 0
        """Motions that had to wait before they could start."""
        self.motions_completed = 0
        self.yields = 0
        """Retreats: the arm backed off an area it could not stop short of."""
        self.slowdowns = 0
        """Times the robot slowed for a reach near its path."""

    @property
    def state(self) -> str | None:
        return self.shown[0] if self.shown is not None else None

    def restart_clock(self, now: float) -> None:
        """The run starts: time per state counts from here."""
        self._shown_since = now

    def show(
        self, state: str, target: str | None, reason: str, motion: str | None, now: float
    ) -> None:
        """Emit a ``robot`` event unless the log shows exactly this already."""
        key = (state, target, reason)
        if key == self.shown:
            return
        if self.shown is not None:
            self._durations[self.shown[0]] += now - self._shown_since
        self.shown, self._shown_since = key, now
        self._emit(
            "robot",
            state=state,
            target=target,
            reason=reason,
            motion=motion if state != "idle" else None,
        )

    def note_slowed(self, slowed: bool) -> None:
        """The robot slowed for a reach (True) or is back at full speed (False)."""
        self.slowdowns += slowed

    def figures(self, now: float) -> dict[str, Any]:
        durations = dict(self._durations)
        if self.shown is not None:
            durations[self.shown[0]] += now - self._shown_since
        return {
            "stops": self.stops,
            "perception_stops": self.perception_stops,
            "waits": self.waits,
            "paused_s": round(durations["stopping"] + durations["paused"], 3),
            "waiting_s": round(durations["waiting"], 3),
            "idle_s": round(durations["idle"], 3),
            "moving_s": round(durations["moving"], 3),
            "lost_s": round(durations["lost"], 3),
            "motions_completed": self.motions_completed,
            "yields": self.yields,
            "slowdowns": self.slowdowns,
        }
