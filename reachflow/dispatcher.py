"""The dispatcher: pauses the robot when the operator is reaching where it is going.

Thesis 4.4, with the standing decision and three holds added so that every doubt ends
with the robot standing still (reachflow is a comfort aid, not a safety function):

- **Prediction.** A prediction naming the area that ``critical_map`` gives for the robot's
  current target joint state pauses it. The predictor emits a decision only when it
  changes, so the decision *stands* until it is withdrawn or replaced (the tracker
  withdraws it when the hand enters an area or the reach times out). While it stands
  the robot stays paused; the resume timer (``resume_after_s``) restarts on every
  prediction event for that area and when the decision stops naming it. A prediction
  for another area (or null) never resumes the robot early.
- **Hand in the area.** While the hand is inside the target's area the robot stays
  paused (and pauses at once if it was heading there without a prediction in time); the
  timer starts when the hand leaves.
- **Perception lost.** No valid hand sample for ``tracking.hand_lost_s`` pauses a moving
  robot and holds a motion about to start, whatever its target; the timer starts when
  valid samples return.
- **Robot link lost.** A backend reporting ``lost`` is never commanded until it reports a
  fresh state; a motion the loss interrupted is issued again, under the same checks.

A task's new motion is checked against its first target before it starts: while a hold
applies the dispatcher reports ``waiting`` instead of starting into the area.
``act_on_predictions=False`` (the ``--no-predict`` baseline) disables all operator holds.
Everything runs on the injected clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from reachflow.clock import Clock, Timer
from reachflow.components import EmitFn, Event, MotionRequest, Robot, RobotStatus, Task
from reachflow.workcell.model import Workcell

ROBOT_STATES = ("idle", "moving", "stopping", "paused", "waiting", "lost")
"""Values of a ``robot`` event's ``state``; ``waiting`` is the dispatcher's own."""

_TIME_EPS = 1e-9

DISPATCHER_KEY = "reachflow.dispatcher"
"""Where ``reachflow run`` puts its dispatcher in the components' shared dict (a task
reads the holds from it to redirect)."""

PERCEPTION_LOST = "perception lost"
"""How the reasons of pauses for missing hand data begin; they are not counted as the
operator's ``stops`` (a reach that stopped the robot) but as ``perception_stops``."""


@dataclass
class _AreaHold:
    """An area the robot must keep out of until ``until``; ``cause`` says why."""

    until: float
    cause: str


class Dispatcher:
    """Between the event stream, the task and the robot: decides move, pause or resume."""

    def __init__(
        self,
        workcell: Workcell,
        robot: Robot | None,
        task: Task | None,
        clock: Clock,
        emit: EmitFn,
        *,
        act_on_predictions: bool = True,
    ) -> None:
        self._workcell = workcell
        self._robot = robot
        self._task = task
        self._clock = clock
        self._emit = emit
        self._act = act_on_predictions
        self._resume_after_s = workcell.resume_after_s
        self._hand_lost_s = workcell.tracking.hand_lost_s

        # What the operator is doing.
        self._decision: str | None = None
        self._hand_area: str | None = None
        self._holds: dict[str, _AreaHold] = {}
        self._last_valid_hand = clock.now()
        self._perception_lost = False
        self._perception_hold_until = -math.inf

        # What the robot is doing.
        self._status = RobotStatus("idle")
        self._paused_by_us = False
        self._pause_reason = ""
        self._moving_reason = ""
        self._idle_reason: str | None = None
        self._pending: MotionRequest | None = None
        self._active: MotionRequest | None = None
        self._active_since = -math.inf
        self._resting_at: str | None = None

        self._wake: Timer | None = None
        self._poll: Timer | None = None
        self._perception_timer: Timer | None = None
        self._reconciling = False
        self._again = False
        self._started = False
        self._closed = False

        # What the summary reports.
        self._shown: tuple[str, str | None, str] | None = None
        self._shown_since = clock.now()
        self._durations = dict.fromkeys(ROBOT_STATES, 0.0)
        self._stops = 0
        self._perception_stops = 0
        self._waits = 0
        self._motions_completed = 0

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> None:
        """Install the robot listener, report its state, ask the task for a first motion."""
        if self._started or self._robot is None:
            return
        self._started = True
        now = self._clock.now()
        self._shown_since = now
        self._last_valid_hand = now
        self._watch_perception()
        self._robot.set_listener(self._on_status)
        self._on_status(self._robot.status())

    def shutdown(self, reason: str) -> None:
        """End of the run, an error or Ctrl-C: pause a moving robot and stop deciding."""
        if self._closed:
            return
        self._closed = True
        for timer in (self._wake, self._poll, self._perception_timer):
            if timer is not None:
                timer.cancel()
        self._pending = None
        if self._robot is None:
            return
        self._pause_reason = f"shutdown: {reason}"
        if self._status.state == "moving":
            try:
                self._robot.pause()
            except Exception as exc:  # the run is ending anyway; say so, do not mask why
                self._emit("warning", message=f"could not pause the robot at shutdown: {exc}")
        elif self._shown is not None and self._shown[0] == "waiting":
            self._show("idle", None, self._pause_reason)

    # ------------------------------------------------------------------ events

    def observe(self, event: Event) -> None:
        """Every event of the run, in order; operator events update the holds."""
        if self._closed or self._robot is None:
            return
        kind = event.get("type")
        now = self._clock.now()
        if kind == "hand":
            if event.get("position") is None:
                return
            self._last_valid_hand = now
            self._watch_perception()
            if not self._perception_lost:
                return
            self._perception_lost = False
            self._perception_hold_until = now + self._resume_after_s
        elif kind == "prediction":
            target = event.get("target")
            if target != self._decision:
                self._end_decision()
                self._decision = target
            if target is not None:
                self._hold(target, f"predicted reach to {target}")
        elif kind == "area":
            area = event.get("area")
            if area != self._hand_area:
                if self._hand_area is not None:
                    self._hold(self._hand_area, f"hand left {self._hand_area}")
                self._hand_area = area
            if area is not None:
                self._end_decision()  # entering an area ends the reach and its decision
        else:
            return
        self._reconcile()

    def _end_decision(self) -> None:
        if self._decision is not None:
            self._hold(self._decision, f"predicted reach to {self._decision}")
            self._decision = None

    def _hold(self, area: str, cause: str) -> None:
        """Keep the robot out of ``area`` for the resume time from now (never shorter)."""
        until = self._clock.now() + self._resume_after_s
        current = self._holds.get(area)
        if current is None or until >= current.until:
            self._holds[area] = _AreaHold(until, cause)

    def _watch_perception(self) -> None:
        """Arm the perception timer unless it is armed: one timer, not one per sample."""
        if self._act and self._perception_timer is None and not self._closed:
            self._perception_timer = self._clock.call_at(
                self._last_valid_hand + self._hand_lost_s, self._check_perception
            )

    def _check_perception(self) -> None:
        """Fires ``hand_lost_s`` after the last valid sample unless a newer one came."""
        self._perception_timer = None
        if self._closed:
            return
        if self._clock.now() + _TIME_EPS < self._last_valid_hand + self._hand_lost_s:
            self._watch_perception()  # a valid sample came meanwhile: wait from that one
            return
        self._perception_lost = True
        self._reconcile()

    # ------------------------------------------------------------------ policy

    def hold_reason(self, target: str | None) -> str | None:
        """Why the robot must not head into ``target`` now, or None when it may."""
        if not self._act:
            return None
        now = self._clock.now()
        if self._perception_lost:
            return f"{PERCEPTION_LOST}: no hand data for {self._hand_lost_s:g} s"
        if self._perception_hold_until > now:
            return f"{PERCEPTION_LOST}: hand data back, resume timer running"
        area = self._workcell.critical_map.get(target) if target is not None else None
        if area is None:
            return None
        if self._hand_area == area:
            return f"hand in {area}"
        if self._decision == area:
            return f"predicted reach to {area}"
        hold = self._holds.get(area)
        if hold is not None and hold.until > now:
            return hold.cause
        return None

    def _reconcile(self) -> None:
        """Bring the robot in line with the holds; re-runs if the robot reports meanwhile."""
        if self._reconciling:
            self._again = True
            return
        self._reconciling = True
        try:
            self._again = True
            while self._again:
                self._again = False
                self._act_once()
        finally:
            self._reconciling = False
        self._schedule_wake()

    def _act_once(self) -> None:
        if self._closed or self._robot is None:
            return
        state, target = self._status.state, self._status.target
        if state == "moving":
            reason = self.hold_reason(target)
            if reason is not None:
                if not self._paused_by_us:  # a backend that reports later is asked again
                    if reason.startswith(PERCEPTION_LOST):
                        self._perception_stops += 1
                    else:
                        self._stops += 1
                self._pause_reason = reason
                self._paused_by_us = True
                self._robot.pause()
        elif state in ("stopping", "paused") and self._paused_by_us:
            reason = self.hold_reason(target)
            if reason is None:
                self._paused_by_us = False
                self._moving_reason = "resumed"
                self._robot.resume()
            elif reason != self._pause_reason:
                self._pause_reason = reason
                self._show(state, target, reason)
        elif state == "idle" and self._pending is not None:
            first = self._first_target(self._pending)
            reason = self.hold_reason(first)
            if reason is not None:
                if self._shown is None or self._shown[0] != "waiting":
                    self._waits += 1
                self._show("waiting", first, reason)
                return
            request, self._pending = self._pending, None
            self._active, self._active_since = request, self._clock.now()
            self._moving_reason = request.purpose or f"motion {request.name}"
            self._robot.execute(request.name, request.waypoints)

    def _first_target(self, request: MotionRequest) -> str | None:
        """The first waypoint the robot will head into (not the one it rests at)."""
        for name in request.waypoints:
            if name != self._resting_at:
                return name
        return None

    def _schedule_wake(self) -> None:
        """One timer at the next moment a hold ends, to resume or start then."""
        now = self._clock.now()
        ends = [h.until for h in self._holds.values() if h.until > now]
        if self._perception_hold_until > now:
            ends.append(self._perception_hold_until)
        when = min(ends, default=None)
        if self._wake is not None:
            if when is not None and self._wake.when == when and not self._wake.cancelled:
                return
            self._wake.cancel()
            self._wake = None
        if when is not None and not self._closed:
            self._wake = self._clock.call_at(when, self._on_wake)

    def _on_wake(self) -> None:
        self._wake = None
        self._reconcile()

    # ------------------------------------------------------------------ robot and task

    def _on_status(self, status: RobotStatus) -> None:
        """The robot's listener: every state, target or motion change of the backend."""
        previous, self._status = self._status, status
        if status.state == "lost":
            self._paused_by_us = False  # nothing commanded before the loss holds any more
            self._show("lost", status.target, status.reason or "robot link lost")
            return
        finished_at_once = False
        if previous.state == "lost":
            if status.state in ("stopping", "paused"):
                # The backend stopped on the loss; resuming it is ours once holds allow.
                self._paused_by_us = True
                self._pause_reason = status.reason or "robot link back"
            elif status.state == "idle" and self._active is not None:
                self._pending, self._active = self._active, None  # interrupted: issue again
        elif status.state == "idle" and self._active is not None:
            self._motions_completed += 1
            self._resting_at = self._active.waypoints[-1] if self._active.waypoints else None
            self._idle_reason = f"finished {self._active.name}"
            finished_at_once = self._clock.now() <= self._active_since
            self._active = None
        self._show(status.state, status.target, self._reason_for(status))
        # Asking the task may start a motion, so the robot reports again inside this call:
        # nothing below may rely on ``status`` any more.
        if status.state == "idle" and self._pending is None and self._active is None:
            if finished_at_once:  # never spin on motions that take no time
                self._ask_task_later()
            elif self._poll is None and self._started:
                self._ask_task()
        self._reconcile()

    def _reason_for(self, status: RobotStatus) -> str:
        if status.state in ("stopping", "paused"):
            if self._paused_by_us or self._closed:
                return self._pause_reason
            return status.reason or "paused by the robot"
        if status.state == "moving":
            return self._moving_reason or status.reason
        return self._idle_reason or status.reason or "ready"

    def _ask_task(self) -> None:
        """The robot is idle: ask the task what to do, or ask again after its poll time."""
        self._poll = None
        if self._closed or self._task is None or self._robot is None:
            return
        if self._status.state != "idle" or self._pending is not None or self._active:
            return
        request = self._task.next_motion(self._clock.now())
        if request is None:
            self._ask_task_later()
            return
        self._pending = request
        self._reconcile()

    def _ask_task_later(self) -> None:
        if self._task is not None and self._poll is None and not self._closed:
            self._poll = self._clock.call_later(max(self._task.poll_s, 1e-3), self._ask_task)

    # ------------------------------------------------------------------ reporting

    def _show(self, state: str, target: str | None, reason: str) -> None:
        """Emit a ``robot`` event when what the log would show changes."""
        key = (state, target, reason)
        if key == self._shown:
            return
        now = self._clock.now()
        if self._shown is not None:
            self._durations[self._shown[0]] += now - self._shown_since
        self._shown, self._shown_since = key, now
        motion = self._active or self._pending
        self._emit(
            "robot",
            state=state,
            target=target,
            reason=reason,
            motion=motion.name if motion is not None and state != "idle" else None,
        )

    def figures(self) -> dict[str, Any]:
        """Robot figures for the summary, plus the task's own."""
        durations = dict(self._durations)
        if self._shown is not None:
            durations[self._shown[0]] += self._clock.now() - self._shown_since
        figures: dict[str, Any] = {
            "stops": self._stops,
            "perception_stops": self._perception_stops,
            "waits": self._waits,
            "paused_s": round(durations["stopping"] + durations["paused"], 3),
            "waiting_s": round(durations["waiting"], 3),
            "idle_s": round(durations["idle"], 3),
            "moving_s": round(durations["moving"], 3),
            "lost_s": round(durations["lost"], 3),
            "motions_completed": self._motions_completed,
        }
        if self._task is not None:
            figures.update(self._task.figures())
        return figures
