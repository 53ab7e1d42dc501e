"""The hold policy: from what the operator does, which areas the robot must keep out of.

Thesis 4.4, with the standing decision and the holds that make every doubt end with the
robot standing still (reachflow is a comfort aid, not a safety function). The policy is
pure: events and the time come in, a :class:`Hold` (or None) comes out. It owns no
clock, no timer and no robot; :class:`reachflow.supervisor.RobotSupervisor` asks it
whenever something changed and wakes itself when :meth:`HoldPolicy.next_end` says a
hold runs out.

- **Prediction.** A prediction naming the area that ``critical_map`` gives for the
  robot's target joint state holds it. The predictor emits a decision only when it
  changes, so the decision *stands* until it is withdrawn or replaced (the tracker
  withdraws it when the hand enters an area or the reach times out: that is the one
  place a reach's decision ends). When the decision stops naming an area, that area
  stays held for ``resume_after_s``; a repeated prediction restarts that time.
- **Probability** (``reactions.pause_probability`` > 0). Every area whose calibrated
  probability in the standing prediction is at least the threshold is held as if it were
  named, and stays held for ``resume_after_s`` after it falls below: the robot pauses on
  P(its area), not on an argmax over all areas.
- **Hand in the area.** While the hand is inside an area, the area is held; when the
  hand leaves, it stays held for ``resume_after_s``.
- **Perception lost.** No valid hand sample for ``hand_lost_s`` holds every joint state,
  until valid samples are back and ``resume_after_s`` has passed.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass

from reachflow.event_records import AreaEvent, EventRecord, HandEvent, PredictionEvent

TIME_EPS = 1e-9
"""Times closer than this are the same instant (float sums of sample periods)."""


class HoldCause(enum.Enum):
    """Why the robot is kept out of an area."""

    PERCEPTION_LOST = "perception lost"
    """No valid hand sample for ``hand_lost_s``: every joint state is held."""
    PERCEPTION_RESUMING = "perception back"
    """Hand data came back; the resume time has not passed yet."""
    HAND_IN_AREA = "hand in area"
    PREDICTED_REACH = "predicted reach"
    """A standing decision names the area, or named it less than ``resume_after_s`` ago."""
    HAND_LEFT = "hand left"
    """The hand left the area less than ``resume_after_s`` ago."""
    SEPARATION = "separation"
    """The distance guard (:mod:`reachflow.separation`): the hand is nearer the arm than
    the protective separation distance, or hand data is lost to it; holds every joint
    state, and is the guard's, not the hold policy's."""

    @property
    def is_perception(self) -> bool:
        """Holds for missing hand data, which are not the operator's doing."""
        return self in (HoldCause.PERCEPTION_LOST, HoldCause.PERCEPTION_RESUMING)


@dataclass(frozen=True)
class Hold:
    """One reason the robot must not head into a joint state now."""

    cause: HoldCause
    text: str
    """What the log and the console say (``predicted reach to QC1``)."""
    area: str | None = None
    """The held area; None for a perception hold, which holds every joint state."""
    arrives_at: float | None = None
    """When the predictor expects the hand in the area (a predicted reach with an ETA)."""


@dataclass
class _AreaHold:
    """An area held until ``until`` (after the decision ended or the hand left)."""

    until: float
    hold: Hold


class HoldPolicy:
    """Turns ``hand``, ``prediction`` and ``area`` events into holds on joint states."""

    def __init__(
        self,
        critical_map: Mapping[str, str | None],
        *,
        resume_after_s: float,
        hand_lost_s: float,
        now: float,
        pause_probability: float = 0.0,
    ) -> None:
        self._critical_map = critical_map
        self._pause_p = pause_probability
        self._likely: frozenset[str] = frozenset()
        """Areas at ``pause_probability`` or more in the standing prediction."""
        self._likely_arrives: dict[str, float] = {}
        """When the hand should enter each of them, where the prediction said."""
        self._resume_after_s = resume_after_s
        self._hand_lost_s = hand_lost_s
        self._decision: str | None = None
        self._decision_arrives: float | None = None
        self._hand_area: str | None = None
        self._timed: dict[str, _AreaHold] = {}
        self.last_valid_hand = now
        """When the last valid hand sample came (the perception deadline counts from it)."""
        self._perception_lost = False
        self._perception_back_until = -math.inf

    # ------------------------------------------------------------------ inputs

    def observe(self, event: EventRecord, now: float) -> bool:
        """Take one event of the run; True when the holds may have changed."""
        match event:
            case HandEvent(position=None):
                return False
            case HandEvent():
                self.last_valid_hand = now
                if not self._perception_lost:
                    return False
                self._perception_lost = False
                self._perception_back_until = now + self._resume_after_s
            case PredictionEvent(target=target, eta_s=eta_s, probabilities=probs, etas=etas):
                if target != self._decision:
                    self._end_decision(now)
                    self._decision = target
                self._decision_arrives = now + eta_s if eta_s is not None else None
                if target is not None:
                    self._hold_for_resume(target, _predicted(target), now)
                if self._pause_p > 0.0:
                    self._update_likely(probs, now)
                    self._likely_arrives = {
                        a: now + eta for a, eta in etas.items() if eta is not None
                    }
            case AreaEvent(area=area):
                if area == self._hand_area:
                    return True
                if self._hand_area is not None:
                    left = self._hand_area
                    self._hold_for_resume(
                        left, Hold(HoldCause.HAND_LEFT, f"hand left {left}", left), now
                    )
                self._hand_area = area
            case _:
                return False
        return True

    def perception_deadline(self) -> float:
        """When hand data counts as lost unless a valid sample comes first."""
        return self.last_valid_hand + self._hand_lost_s

    def check_perception(self, now: float) -> bool:
        """Time passed: True when perception is lost as of ``now`` (and it now holds)."""
        if now + TIME_EPS < self.perception_deadline():
            return False
        self._perception_lost = True
        return True

    # ------------------------------------------------------------------ outputs

    def hold(self, joint_state: str | None, now: float) -> Hold | None:
        """Why the robot must not head into ``joint_state`` now, or None when it may."""
        everything = self.global_hold(now)
        if everything is not None:
            return everything
        area = self._critical_map.get(joint_state) if joint_state is not None else None
        if area is None:
            return None
        return self.area_hold(area, now)

    def global_hold(self, now: float) -> Hold | None:
        """A hold on every joint state (hand data lost or just back), or None."""
        if self._perception_lost:
            return Hold(
                HoldCause.PERCEPTION_LOST,
                f"perception lost: no hand data for {self._hand_lost_s:g} s",
            )
        if self._perception_back_until > now:
            return Hold(
                HoldCause.PERCEPTION_RESUMING,
                "perception lost: hand data back, resume timer running",
            )
        return None

    def area_hold(self, area: str, now: float) -> Hold | None:
        """Why the robot must keep out of ``area`` now, or None."""
        if self._hand_area == area:
            return Hold(HoldCause.HAND_IN_AREA, f"hand in {area}", area)
        if self._decision == area:
            return _predicted(area, self._decision_arrives)
        if area in self._likely:
            return _predicted(area, self._likely_arrives.get(area))
        timed = self._timed.get(area)
        if timed is not None and timed.until > now:
            return timed.hold
        return None

    def held_areas(self, now: float) -> dict[str, Hold]:
        """Every area the operator holds now (in, heading for, or just left), by name."""
        names = {
            n for n in (*self._timed, *self._likely, self._hand_area, self._decision)
            if n is not None
        }
        holds = {area: self.area_hold(area, now) for area in sorted(names)}
        return {area: hold for area, hold in holds.items() if hold is not None}

    def next_end(self, now: float) -> float | None:
        """The next moment after ``now`` a timed hold runs out (to resume or start then)."""
        ends = [h.until for h in self._timed.values() if h.until > now]
        if self._perception_back_until > now:
            ends.append(self._perception_back_until)
        return min(ends, default=None)

    # ------------------------------------------------------------------ internals

    def _update_likely(self, probs: Mapping[str, float], now: float) -> None:
        """Hold the areas at the threshold; one that falls below stays held for the
        resume time, like a withdrawn decision."""
        likely = frozenset(a for a, p in probs.items() if p >= self._pause_p)
        for area in likely | self._likely:
            self._hold_for_resume(area, _predicted(area), now)
        self._likely = likely

    def _end_decision(self, now: float) -> None:
        if self._decision is not None:
            self._hold_for_resume(self._decision, _predicted(self._decision), now)
            self._decision = None

    def _hold_for_resume(self, area: str, hold: Hold, now: float) -> None:
        """Keep ``area`` held for the resume time from now (never shorter)."""
        until = now + self._resume_after_s
        current = self._timed.get(area)
        if current is None or until >= current.until:
            self._timed[area] = _AreaHold(until, hold)


def _predicted(area: str, arrives_at: float | None = None) -> Hold:
    return Hold(HoldCause.PREDICTED_REACH, f"predicted reach to {area}", area, arrives_at)
