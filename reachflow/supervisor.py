"""The robot supervisor: runs the robot's state machine under the hold policy.

Between the event stream, the task and the robot backend. It asks the task for a motion
whenever the robot is idle, starts it unless its first target is held (then it reports
``waiting``), pauses a moving robot whose target becomes held, and resumes it when no
hold applies. What is held is :class:`reachflow.holds.HoldPolicy`'s answer; the
supervisor only brings the robot in line with it, on the injected clock, and wakes
itself when a hold runs out or hand data may count as lost.

- **Robot link lost.** A backend reporting ``lost`` is never commanded until it reports
  a fresh state; a motion the loss interrupted is issued again, under the same checks.
- ``act_on_predictions=False`` (the ``--no-predict`` baseline) applies no hold at all.
- :meth:`shutdown` (end of data, Ctrl-C, an error) pauses a moving robot first.

It provides :class:`reachflow.services.HoldView` to the run's components.
"""

from __future__ import annotations

import math
from typing import Any

from reachflow.clock import Clock, Timer
from reachflow.components import EmitFn, MotionRequest, Robot, RobotStatus, Task
from reachflow.event_records import EventRecord, HandEvent
from reachflow.holds import Hold, HoldPolicy
from reachflow.robot_report import RobotReport
from reachflow.workcell.model import Workcell


class RobotSupervisor:
    """Decides move, pause or resume; the run's only caller of the robot backend."""

    consumes = ("hand", "prediction", "area")
    """What the hold policy reads: valid samples, decisions and the hand's area."""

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
        self._robot = robot
        self._task = task
        self._clock = clock
        self._emit = emit
        self._act = act_on_predictions
        self.policy = HoldPolicy(
            workcell.critical_map,
            resume_after_s=workcell.resume_after_s,
            hand_lost_s=workcell.tracking.hand_lost_s,
            now=clock.now(),
        )
        self.report = RobotReport(emit, clock.now())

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

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> None:
        """Install the robot listener, report its state, ask the task for a first motion."""
        if self._started or self._robot is None:
            return
        self._started = True
        now = self._clock.now()
        self.report.restart_clock(now)
        self.policy.last_valid_hand = now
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
        elif self.report.state == "waiting":
            self._show("idle", None, self._pause_reason)

    # ------------------------------------------------------------------ inputs

    def observe(self, event: EventRecord) -> None:
        """Every event of the run, in order; operator events go to the hold policy."""
        if self._closed or self._robot is None:
            return
        changed = self.policy.observe(event, self._clock.now())
        if isinstance(event, HandEvent) and event.position is not None:
            self._watch_perception()  # the deadline moved: a valid sample came
        if changed:
            self._reconcile()

    def hold(self, joint_state: str | None) -> Hold | None:
        """:class:`reachflow.services.HoldView`: why the robot must not head into
        ``joint_state`` now, or None when it may."""
        if not self._act:
            return None
        return self.policy.hold(joint_state, self._clock.now())

    def _watch_perception(self) -> None:
        """Arm the perception timer unless it is armed: one timer, not one per sample."""
        if self._act and self._perception_timer is None and not self._closed:
            self._perception_timer = self._clock.call_at(
                self.policy.perception_deadline(), self._check_perception
            )

    def _check_perception(self) -> None:
        """Fires at the perception deadline unless a newer valid sample moved it."""
        self._perception_timer = None
        if self._closed:
            return
        if not self.policy.check_perception(self._clock.now()):
            self._watch_perception()  # a valid sample came meanwhile: wait from that one
            return
        self._reconcile()

    # ------------------------------------------------------------------ acting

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
            hold = self.hold(target)
            if hold is not None:
                if not self._paused_by_us:  # a backend that reports later is asked again
                    if hold.cause.is_perception:
                        self.report.perception_stops += 1
                    else:
                        self.report.stops += 1
                self._pause_reason = hold.text
                self._paused_by_us = True
                self._robot.pause()
        elif state in ("stopping", "paused") and self._paused_by_us:
            hold = self.hold(target)
            if hold is None:
                self._paused_by_us = False
                self._moving_reason = "resumed"
                self._robot.resume()
            elif hold.text != self._pause_reason:
                self._pause_reason = hold.text
                self._show(state, target, hold.text)
        elif state == "idle" and self._pending is not None:
            first = self._first_target(self._pending)
            hold = self.hold(first)
            if hold is not None:
                if self.report.state != "waiting":
                    self.report.waits += 1
                self._show("waiting", first, hold.text)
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
        when = self.policy.next_end(self._clock.now())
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
            self.report.motions_completed += 1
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
        motion = self._active or self._pending
        self.report.show(
            state, target, reason, motion.name if motion is not None else None,
            self._clock.now(),
        )

    def figures(self) -> dict[str, Any]:
        """Robot figures for the summary, plus the task's own."""
        figures = self.report.figures(self._clock.now())
        if self._task is not None:
            figures.update(self._task.figures())
        return figures
