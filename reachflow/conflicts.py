"""Which reaction a held area calls for, from where the arm is and where it will pass.

The hold policy says which areas the operator claims (:mod:`reachflow.holds`). The
thesis pauses the robot when the area is the one its target joint state reaches into.
That misses the contacts that remain: the arm arriving too close to stop outside the
area, the arm still in a slot it is leaving, the forearm sweeping past another slot on
the way. With the arm's geometry (:mod:`reachflow.sweep`) each held area gets one of:

- **none**: the segment the arm is on never comes within ``margin_m`` of it (later
  segments are judged at the waypoint where they start, where the arm is at rest);
- **slow**: a predicted reach to an area the segment passes within ``slow_margin_m``;
- **pause**: the path meets the area, and a pause (braking along the path) stops the
  arm before it comes within ``margin_m``;
- **continue**: the arm is within the area now and the segment it is on takes it out;
  braking would leave it standing in the slot the hand is heading for, so it carries
  on (and is judged again as it goes, so a later return to the area is paused);
- **yield**: the arm is in the area, or cannot stop before it: it retreats along the
  path it came by to the joint state before, if that pose is clear of every held area
  and, for a predicted reach with an ETA, the retreat clears the area before the hand
  arrives; otherwise it pauses (moving near an arriving hand is the larger risk).

A "hand left" hold on an area the segment only passes (does not end in) asks nothing:
the hand is gone, and the resume timer exists to let a hand clear the slot the arm goes
into. A hold without an area (perception lost, the separation guard) always pauses.
"""

from __future__ import annotations

import enum
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from reachflow.holds import Hold, HoldCause
from reachflow.sweep import PathClearance, SweepModel
from reachflow.workcell.model import ReactionConfig


class Reaction(enum.IntEnum):
    """Ordered by how much they do: the strongest any held area asks for wins."""

    NONE = 0
    SLOW = 1
    CONTINUE = 2
    PAUSE = 3
    YIELD = 4


@dataclass(frozen=True)
class Conflict:
    """What to do about the held areas now, and why (for the log)."""

    reaction: Reaction
    hold: Hold | None
    why: str
    retreat_to: str | None = None


NO_CONFLICT = Conflict(Reaction.NONE, None, "")


@dataclass(frozen=True)
class ArmMotion:
    """Where the arm is on its motion: for the judge, which needs no robot."""

    joints: Sequence[float]
    """Joint values now."""
    stop_joints: Sequence[float]
    """Where a pause would bring the arm to rest."""
    ahead: Sequence[str]
    """The waypoints still to reach, the one it is heading for first."""
    came_from: str | None
    """The joint state it left last: where a retreat goes."""
    velocities: Sequence[float] | None = None
    """Joint velocities now (to time the braking); None: the arm stands still."""
    now: float = 0.0
    """The run's time, to compare with a hold's expected arrival."""


class ConflictJudge:
    """Judges a moving (or paused) arm's conflicts with held areas, and a motion's start."""

    def __init__(
        self,
        sweep: SweepModel,
        joint_states: Mapping[str, Sequence[float]],
        config: ReactionConfig,
        areas: Sequence[str],
    ) -> None:
        self._sweep = sweep
        self._states = {name: np.asarray(q, dtype=float) for name, q in joint_states.items()}
        self._config = config
        self.areas = tuple(areas)
        """The areas whose clearance counts (the workcell's critical ones)."""

    # ------------------------------------------------------------------ moving

    def judge(self, held: Mapping[str, Hold], arm: ArmMotion) -> Conflict:
        """The strongest reaction any held area calls for."""
        areas = {area: hold for area, hold in held.items() if area in self.areas}
        if not areas or not arm.ahead:
            return NO_CONFLICT
        sweep = _ArmSweep(self._sweep, arm, self._states[arm.ahead[0]])
        worst = NO_CONFLICT
        for area, hold in areas.items():
            conflict = self._judge_area(area, hold, arm, held, sweep)
            if conflict.reaction > worst.reaction:
                worst = conflict
        return worst

    def _judge_area(
        self, area: str, hold: Hold, arm: ArmMotion, held: Mapping[str, Hold],
        sweep: _ArmSweep,
    ) -> Conflict:
        margin = self._config.margin_m
        # Only the segment the arm is on: the backends come to rest at every waypoint
        # and the supervisor judges again there, so a later segment's conflict pauses
        # the arm at the waypoint before it, not wherever it is now.
        segment = sweep.segment
        ahead = segment.closest(area)
        if hold.cause is HoldCause.HAND_LEFT and not self._ends_in(area, segment):
            # The hand has left an area the arm only passes: the resume timer is there to
            # let a hand clear the slot the arm goes into, not one it sweeps by.
            return NO_CONFLICT
        if ahead >= margin:
            if ahead < self._config.slow_margin_m and hold.cause is HoldCause.PREDICTED_REACH:
                return Conflict(Reaction.SLOW, hold, f"{hold.text}: path passes {ahead:.2f} m "
                                f"from {area}")
            return NO_CONFLICT
        if sweep.braking.closest(area) >= margin:
            return Conflict(Reaction.PAUSE, hold, hold.text)  # the thesis' pause
        if segment.closest(area, 0.0, 0.0) < margin and self._leaving(area, segment):
            return Conflict(Reaction.CONTINUE, hold, f"{hold.text}: the arm is leaving {area}")
        retreat = self._retreat_target(arm, held)
        if retreat is None:
            why = "nowhere clear to retreat to" if self._config.retreat else "retreat is off"
            return Conflict(Reaction.PAUSE, hold, f"{hold.text}: too close to stop outside "
                            f"{area}, {why}")
        clear_in = self._time_to_clear(area, arm, segment)
        if hold.arrives_at is not None and (
            clear_in is None or arm.now + clear_in > hold.arrives_at
        ):
            # Backing off would still be near the slot when the hand gets there, moving:
            # stopping is the smaller risk.
            return Conflict(Reaction.PAUSE, hold, f"{hold.text}: too close to stop outside "
                            f"{area}, and the hand arrives before a retreat clears it")
        return Conflict(Reaction.YIELD, hold, f"{hold.text}: too close to stop outside "
                        f"{area}; retreating to {retreat}", retreat)

    def _time_to_clear(self, area: str, arm: ArmMotion, path: PathClearance) -> float | None:
        """Seconds until a retreat has the arm ``margin_m`` clear of ``area`` again: braking
        to rest, then back along the segment to where it entered the margin.

        Braking at constant deceleration covers ``d = v·t/2``; moving back from rest
        with the same acceleration takes ``t·sqrt(d_back/d)``. None when the arm does not
        move (nothing to time by) or the segment gives no way out.
        """
        now = np.asarray(arm.joints, dtype=float)
        stop = np.asarray(arm.stop_joints, dtype=float)
        velocity = np.abs(np.asarray(arm.velocities if arm.velocities is not None else [0.0]))
        end = self._segment_end(arm)
        if end is None:
            return None
        span = np.abs(end - now)
        axis = int(np.argmax(span))
        braking = abs(stop[axis] - now[axis])
        speed = float(velocity[axis]) if velocity.size > axis else 0.0
        if speed <= 1e-9 or braking <= 1e-12:
            return None
        brake_s = 2.0 * braking / speed
        entry = path.first_within(area, self._config.margin_m)
        if entry is None:
            return brake_s
        # Fractions of the rest of the segment: from now (0) to its end (1).
        stop_fraction = braking / span[axis] if span[axis] > 0 else 0.0
        back = max(0.0, stop_fraction - entry) * span[axis]
        return brake_s * (1.0 + float(np.sqrt(back / braking)))

    def _segment_end(self, arm: ArmMotion) -> np.ndarray | None:
        if not arm.ahead or arm.ahead[0] not in self._states:
            return None
        return self._states[arm.ahead[0]]

    def _ends_in(self, area: str, path: PathClearance) -> bool:
        """The segment ends with the arm within ``margin_m`` of the area (it goes there)."""
        return bool(path.clearance[area][-1] < self._config.margin_m)

    def _leaving(self, area: str, segment: PathClearance) -> bool:
        """The segment the arm is on takes it out of the area. A later segment may bring
        it back: the supervisor judges again as it goes, and pauses it before then."""
        last_in = segment.last_within(area, self._config.margin_m)
        return last_in is not None and last_in < 1.0 - 1e-9

    def _retreat_target(self, arm: ArmMotion, held: Mapping[str, Hold]) -> str | None:
        if not self._config.retreat or arm.came_from is None:
            return None
        if arm.came_from not in self._states:
            return None
        pose = self._states[arm.came_from]
        clear = self._sweep.pose_areas(pose, self._config.margin_m)
        if any(area in held for area in clear if area in self.areas):
            return None
        return arm.came_from

    # ------------------------------------------------------------------ starting

    def judge_start(
        self, held: Mapping[str, Hold], joints: Sequence[float], waypoints: Sequence[str]
    ) -> Hold | None:
        """Why a motion from ``joints`` through ``waypoints`` may not start now, or None.

        It may start when no held area comes within ``margin_m`` of its first segment,
        or when the arm stands in a held area and that segment takes it out (waiting
        would keep it there). Later segments are judged as the arm goes.
        """
        margin = self._config.margin_m
        if not waypoints:
            return None
        segment = self._sweep.segment(joints, self._states[waypoints[0]], cache=False)
        for area, hold in held.items():
            if area not in self.areas or segment.closest(area) >= margin:
                continue
            if hold.cause is HoldCause.HAND_LEFT and not self._ends_in(area, segment):
                continue
            if segment.closest(area, 0.0, 0.0) < margin and self._leaving(area, segment):
                continue
            return hold
        return None


class _ArmSweep:
    """The clearances one judgement needs, each computed once for every held area: the
    rest of the segment the arm is on, and (only if asked) the path a pause brakes along."""

    def __init__(self, sweep: SweepModel, arm: ArmMotion, segment_end: np.ndarray) -> None:
        self._sweep = sweep
        self._now = np.asarray(arm.joints, dtype=float)
        self._stop = np.asarray(arm.stop_joints, dtype=float)
        self.segment = sweep.segment(self._now, segment_end, cache=False)

    @functools.cached_property
    def braking(self) -> PathClearance:
        return self._sweep.segment(self._now, self._stop, cache=False)
