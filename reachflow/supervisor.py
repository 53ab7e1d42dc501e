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
- **Distance guard** (``guard:``, ``--guard distance``; :mod:`reachflow.separation`):
  every hand event is assessed; a stop is a :attr:`HoldCause.SEPARATION` hold on every
  joint state (so a moving robot pauses and nothing starts), otherwise the verdict's
  speed scale is applied to the robot when it changes. It applies also when
  ``act_on_predictions`` is False: that is the distance-only baseline.

It provides :class:`reachflow.services.HoldView` to the run's components.
"""

from __future__ import annotations

import math
from typing import Any

from reachflow.clock import Clock, Timer
from reachflow.components import EmitFn, MotionRequest, Robot, RobotStatus, Task
from reachflow.conflicts import NO_CONFLICT, ArmMotion, Conflict, ConflictJudge, Reaction
from reachflow.event_records import AreaEvent, EventRecord, HandEvent
from reachflow.hold_ledger import HoldLedger
from reachflow.holds import Hold, HoldCause, HoldPolicy
from reachflow.motion_progress import MotionProgress, waypoints_ahead
from reachflow.robot_report import RobotReport
from reachflow.separation import SeparationGuard, SeparationVerdict
from reachflow.services import RobotGeometry
from reachflow.sweep import SweepModel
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
        guard: SeparationGuard | None = None,
        geometry: RobotGeometry | None = None,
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
            pause_probability=workcell.reactions.pause_probability,
        )
        self.report = RobotReport(emit, clock.now())
        self._geometry = geometry
        self._judge = _conflict_judge(workcell, geometry)
        self._progress = MotionProgress()
        self._retreating = False
        self._slowed = False
        self._slow_speed = workcell.reactions.slow_speed
        self.ledger = HoldLedger(workcell.resume_after_s)
        self._current_hold: Hold | None = None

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

        self._guard = guard
        self._guard_hold: Hold | None = None
        self._scale = 1.0
        """The speed scale the robot was last given."""
        self._guard_scale = 1.0
        self._scale_since = clock.now()
        self._slowed_s = 0.0
        self.guard_stops = 0
        self.speed_changes = 0

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> None:
        """Install the robot listener, report its state, ask the task for a first motion."""
        if self._started or self._robot is None:
            return
        self._started = True
        now = self._clock.now()
        self.report.restart_clock(now)
        self.policy.last_valid_hand = now
        self._watch_perception()  # a sensor silent from the start still stops the robot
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
        if isinstance(event, AreaEvent):
            self.ledger.hand_in(event.area, self._clock.now())
        changed = self.policy.observe(event, self._clock.now())
        if isinstance(event, HandEvent) and event.position is not None:
            self._watch_perception()  # the deadline moved: a valid sample came
        if self._guard is not None and isinstance(event, HandEvent):
            changed = self._guard_observe(event.position) or changed
        if changed:
            self._reconcile()

    def hold(self, joint_state: str | None) -> Hold | None:
        """:class:`reachflow.services.HoldView`: why the robot must not head into
        ``joint_state`` now, or None when it may."""
        if self._guard_hold is not None:
            return self._guard_hold
        if not self._act:
            return None
        return self.policy.hold(joint_state, self._clock.now())

    def _watch_perception(self) -> None:
        """Arm the perception timer unless it is armed: one timer, not one per sample, for
        the hold policy and the distance guard alike."""
        acting = self._act or self._guard is not None
        if acting and self._perception_timer is None and not self._closed:
            self._perception_timer = self._clock.call_at(
                self.policy.perception_deadline(), self._check_perception
            )

    def _check_perception(self) -> None:
        """Fires at the perception deadline unless a newer valid sample moved it."""
        self._perception_timer = None
        if self._closed:
            return
        now = self._clock.now()
        if not self.policy.check_perception(now):
            self._watch_perception()  # a valid sample came meanwhile: wait from that one
            return
        self._reconcile()
        # A sensor gone silent sends no hand events at all: the guard must stop it now.
        if self._guard is not None and self._guard_apply(self._guard.assess(now, None)):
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
            if not self._retreating:
                self._act_moving(self.conflict(target))
        elif state in ("stopping", "paused") and self._paused_by_us:
            conflict = self.conflict(target)
            if conflict.reaction is Reaction.YIELD:
                self._retreat(conflict)
            elif conflict.reaction < Reaction.PAUSE:
                self._paused_by_us = False
                self._moving_reason = "resumed"
                self._set_slow(conflict)
                self._robot.resume()
            elif conflict.why != self._pause_reason:
                self._pause_reason = conflict.why
                self._current_hold = conflict.hold
                self._show(state, target, conflict.why)
        elif state == "idle" and self._pending is not None:
            hold = self._start_hold(self._pending)
            if hold is not None:
                if self.report.state != "waiting":
                    self.report.waits += 1
                self._current_hold = hold
                self._show("waiting", self._first_target(self._pending), hold.text)
                return
            request, self._pending = self._pending, None
            self._active, self._active_since = request, self._clock.now()
            self._moving_reason = request.purpose or f"motion {request.name}"
            self._progress.start(request.waypoints, self._resting_at)
            self._robot.execute(request.name, request.waypoints)

    def _act_moving(self, conflict: Conflict) -> None:
        """A moving arm: pause, retreat, slow or carry on, as the conflict asks."""
        assert self._robot is not None
        if conflict.reaction is Reaction.YIELD:
            self._retreat(conflict)
        elif conflict.reaction is Reaction.PAUSE:
            assert conflict.hold is not None
            if not self._paused_by_us:  # a backend that reports later is asked again
                if conflict.hold.cause.is_perception:
                    self.report.perception_stops += 1
                elif conflict.hold.cause is not HoldCause.SEPARATION:  # counted by the guard
                    self.report.stops += 1
            self._pause_reason = conflict.why
            self._current_hold = conflict.hold
            self._paused_by_us = True
            self._robot.pause()
        else:
            self._set_slow(conflict)

    def conflict(self, target: str | None) -> Conflict:
        """What the holds ask of an arm heading for ``target`` now: the geometry's answer
        where the robot has one, else the critical map's (pause for a held target)."""
        if self._guard_hold is not None:  # the distance guard acts with prediction off too
            return Conflict(Reaction.PAUSE, self._guard_hold, self._guard_hold.text)
        if not self._act:
            return NO_CONFLICT
        now = self._clock.now()
        everything = self.policy.global_hold(now)
        if everything is not None:
            return Conflict(Reaction.PAUSE, everything, everything.text)
        mapped = self.policy.hold(target, now)
        found = NO_CONFLICT
        if self._judge is not None and self._geometry is not None:
            arm = ArmMotion(
                joints=self._geometry.joints(),
                stop_joints=self._geometry.stop_joints(),
                ahead=self._progress.ahead or ([target] if target else []),
                came_from=self._progress.came_from,
                velocities=self._geometry.joint_velocities(),
                now=now,
            )
            found = self._judge.judge(self.policy.held_areas(now), arm)
        if mapped is not None and found.reaction < Reaction.PAUSE:
            return Conflict(Reaction.PAUSE, mapped, mapped.text)
        return found

    def _start_hold(self, request: MotionRequest) -> Hold | None:
        """Why ``request`` may not start yet: its first target held, or (with the arm's
        geometry) a held area its path would meet."""
        first = self._first_target(request)
        hold = self.hold(first)
        if hold is not None or not self._act or self._judge is None or self._geometry is None:
            return hold
        ahead = waypoints_ahead(request.waypoints, self._resting_at)
        return self._judge.judge_start(
            self.policy.held_areas(self._clock.now()), self._geometry.joints(), ahead
        )

    def _retreat(self, conflict: Conflict) -> None:
        """Yield: back off to the joint state the arm came from, then re-issue the rest."""
        assert self._robot is not None and conflict.retreat_to is not None
        if not self._robot.supports_retreat:
            self._act_moving(Conflict(Reaction.PAUSE, conflict.hold, conflict.why))
            return
        self.report.yields += 1
        self._current_hold = conflict.hold
        self._retreating = True
        self._paused_by_us = False
        self._moving_reason = f"yield: {conflict.why}"
        self._progress.retreating_to(conflict.retreat_to)
        self._set_slow(NO_CONFLICT)
        self._robot.retreat("yield", conflict.retreat_to)

    def _set_slow(self, conflict: Conflict) -> None:
        """Slow the robot for a reach near its path; back to full speed when it ends."""
        slow = conflict.reaction is Reaction.SLOW
        if slow == self._slowed:
            return
        self._slowed = slow
        self.report.note_slowed(slow)
        self._apply_speed(conflict.why if slow else "reach ended")

    def _first_target(self, request: MotionRequest) -> str | None:
        """The first waypoint the robot will head into (not the one it rests at)."""
        return next(iter(waypoints_ahead(request.waypoints, self._resting_at)), None)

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
        elif status.state == "idle" and self._active is not None and self._retreating:
            self._back_from_retreat()
        elif status.state == "idle" and self._active is not None:
            self.report.motions_completed += 1
            self._resting_at = self._active.waypoints[-1] if self._active.waypoints else None
            self._idle_reason = f"finished {self._active.name}"
            finished_at_once = self._clock.now() <= self._active_since
            self._active = None
            self._progress.finished()
        elif status.state == "moving":
            self._progress.heading_for(status.target)
        self._show(status.state, status.target, self._reason_for(status))
        # Asking the task may start a motion, so the robot reports again inside this call:
        # nothing below may rely on ``status`` any more.
        if status.state == "idle" and self._pending is None and self._active is None:
            if finished_at_once:  # never spin on motions that take no time
                self._ask_task_later()
            elif self._poll is None and self._started:
                self._ask_task()
        self._reconcile()

    def _back_from_retreat(self) -> None:
        """The retreat ended: the rest of the job waits, under the usual start checks,
        until the conflict clears (the task is not asked: its motion is not done)."""
        assert self._active is not None
        self._retreating = False
        self._resting_at = self._progress.came_from
        rest = tuple(self._progress.ahead)
        self._idle_reason = f"yielded; {self._active.name} resumes when clear"
        if rest:
            self._pending = MotionRequest(self._active.name, rest, self._active.purpose)
        else:
            self.report.motions_completed += 1
        self._active = None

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
        held = (
            (state in ("stopping", "paused") and self._paused_by_us)
            or state == "waiting"
            or (state == "moving" and self._retreating)
        )
        self.ledger.holding(self._current_hold if held else None, self._clock.now())
        motion = self._active or self._pending
        self.report.show(
            state, target, reason, motion.name if motion is not None else None,
            self._clock.now(),
        )

    def figures(self) -> dict[str, Any]:
        """Robot figures for the summary, plus the guard's and the task's own."""
        figures = self.report.figures(self._clock.now())
        if self._robot is not None:
            figures.update(self.ledger.figures(self._clock.now()))
        figures.update(self._guard_figures())
        if self._task is not None:
            figures.update(self._task.figures())
        return figures

    # ------------------------------------------------------------------ distance guard

    def _guard_observe(self, position: Any) -> bool:
        """A hand event for the distance guard; True when its hold changed."""
        assert self._guard is not None
        return self._guard_apply(self._guard.assess(self._clock.now(), position))

    def _guard_apply(self, verdict: SeparationVerdict) -> bool:
        """Stop (a hold on every joint state) or set the verdict's speed scale; the hold's
        text is the stop's, kept until it ends, so the log is not rewritten per sample."""
        before = self._guard_hold
        if verdict.stop and before is None:
            if self._status.state == "moving":
                self.guard_stops += 1
            self._guard_hold = Hold(HoldCause.SEPARATION, verdict.text)
        elif not verdict.stop:
            self._guard_hold = None
        self._guard_speed(verdict.speed_scale, verdict.text)
        return (before is None) != (self._guard_hold is None)

    def _guard_speed(self, scale: float, reason: str) -> None:
        """The guard allows ``scale`` now (it quantises it, so this is not per sample)."""
        if scale != self._guard_scale:
            self._guard_scale = scale
            self._apply_speed(reason)

    def _apply_speed(self, reason: str) -> None:
        """Run at the lower of what the guard allows and the slowing for a reach."""
        if self._robot is None or not self._robot.supports_speed_scale:
            return
        scale = min(self._guard_scale, self._slow_speed if self._slowed else 1.0)
        if scale == self._scale or self._status.state == "lost":
            return
        now = self._clock.now()
        if self._scale < 1.0:
            self._slowed_s += now - self._scale_since
        self._robot.set_speed_scale(scale)
        self._scale, self._scale_since = scale, now
        self.speed_changes += 1
        self._emit("speed", scale=scale, reason=reason)

    def _guard_figures(self) -> dict[str, Any]:
        """Time below full speed (when the speed ever changed), and the guard's figures."""
        if self._guard is None and not self.speed_changes:
            return {}
        slowed = self._slowed_s
        if self._scale < 1.0:
            slowed += self._clock.now() - self._scale_since
        figures: dict[str, Any] = {"slowed_s": round(slowed, 3)}
        if self._guard is not None:
            figures.update(guard="distance", guard_stops=self.guard_stops,
                           speed_changes=self.speed_changes)
        return figures


def _conflict_judge(workcell: Workcell, geometry: RobotGeometry | None) -> ConflictJudge | None:
    """A judge for the arm's geometry, when the robot has one and joint states exist."""
    if geometry is None or not workcell.joint_states or not workcell.reactions.geometry:
        return None
    critical = [area for area in workcell.areas.values() if area.critical]
    if not critical:
        return None
    sweep = SweepModel(geometry.surface_model(), critical)
    return ConflictJudge(
        sweep, workcell.joint_states, workcell.reactions, [a.name for a in critical]
    )
