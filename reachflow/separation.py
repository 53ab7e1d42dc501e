"""The distance-only safeguard: speed and separation monitoring as ISO/TS 15066 describes it.

What a buyer has today without prediction (a laser scanner or a 3-D camera watching
the separation between person and arm): the robot slows down as the separation shrinks
and stops when it is below the *protective separation distance*

    S = v_h·(T_r + T_s) + v_r·T_r + B + C

- ``v_h``: the hand's approach speed (ISO 13855: 1.6 m/s);
- ``T_r``: the reaction time, from the hand being where it is to the robot starting to
  brake (sensor period, pipeline, the controller's command latency);
- ``T_s``, ``B``: the robot's stopping time and distance from its present speed;
- ``v_r``: the arm's present speed towards the hand;
- ``C``: an intrusion allowance: how far a hand reaches beyond the point the sensor
  tracks (the wrist), plus the sensor's uncertainty.

Speed scaling, as products do it (protective and warning fields, SICK/Pilz/Veo style):
at a scale ``k`` of full speed the arm brakes in ``k·T_s`` over ``k²·B`` (constant
deceleration) and approaches at most ``k`` times as fast, so ``S`` shrinks with ``k``.
Between ``S(k_min) + m`` and ``S(k_min) + m + band`` the allowed scale rises linearly
from ``k_min`` to 1, with ``m = v_h·T_r`` (the hand's approach while a slow-down takes
effect); by default the band is ``S(1) − S(k_min)``, the chord of the convex ``S(k)``,
so the allowed speed never has a protective distance larger than the separation. Below
``S`` at the commanded scale the robot stops; it resumes once the separation has been at
least ``S(k_min)`` (robot standing) for the workcell's ``resume_after_s``.

Lost hand data fails towards stopping, as the hold policy does: a short dropout uses the
last position, moved ``v_h`` closer for every second of its age; after ``hand_lost_s``
without a valid sample the robot stops.

The module is pure: positions and the time in, a :class:`SeparationVerdict` out. The arm
comes from the :class:`~reachflow.services.RobotGeometry` service (its capsules in the
workcell frame); ``v_r`` from two successive snapshots of them.

**Not a safety function.** A real speed-and-separation monitor needs a safety-rated
sensor and a safety-rated controller (ISO 13849 PL d, or the robot's own safety
functions); this one is for comparing what prediction buys against what a distance
guard would do, and as a comfort layer beside prediction (docs/safeguard.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from reachflow.services import Capsule, RobotGeometry
from reachflow.settings import Settings, option

MEASURED_STOPPING_TIME_S = 0.40
"""Worst case over every segment of workcells/quality-control-sim.yaml, the pybullet UR10
paused from speed 1.0 (``benchmarks/bench_stopping.py``)."""
MEASURED_STOPPING_DISTANCE_M = 0.40
"""The same measurement's worst path travelled by the fastest point of the arm (the tool
centre point, 1.9 m/s at the pause) until it stood still."""


class SeparationSettings(Settings):
    """The ``guard:`` section of a workcell (``guard: distance`` takes every default)."""

    type: Literal["distance"] = option(
        "distance", description="The kind of guard: distance (speed and separation monitoring)."
    )
    hand_speed_m_s: float = option(
        1.6,
        exclusive_minimum=0,
        description="v_h, the hand's approach speed, m/s (ISO 13855 for hand and arm).",
    )
    reaction_time_s: float = option(
        0.1,
        minimum=0,
        description="T_r, from the hand being somewhere to the robot starting to brake, "
        "seconds: a 30 Hz sensor's period (33 ms), the pipeline (pose model 20-40 ms), the "
        "controller's command latency and one control cycle (8 ms), rounded up.",
    )
    stopping_time_s: float = option(
        MEASURED_STOPPING_TIME_S,
        minimum=0,
        description="T_s, the robot's stopping time from full speed, seconds; measured on "
        "the simulated UR10 by benchmarks/bench_stopping.py.",
    )
    stopping_distance_m: float = option(
        MEASURED_STOPPING_DISTANCE_M,
        minimum=0,
        description="B, the distance the fastest point of the arm travels while stopping "
        "from full speed, metres; measured like stopping_time_s.",
    )
    intrusion_m: float = option(
        0.1,
        minimum=0,
        description="C, the intrusion allowance, metres: how far the hand reaches past "
        "the tracked wrist point, plus the sensor's uncertainty (docs/safeguard.md).",
    )
    stopping_scales_with_speed: bool = option(
        True,
        description="At a speed scale k the robot stops in k·T_s over k²·B (it brakes at "
        "a constant deceleration); false: always the full-speed figures.",
    )
    slow_band_m: float | None = option(
        None,
        exclusive_minimum=0,
        description="Width of the speed-scaling band, metres: from S(min_speed_scale) + "
        "v_h·T_r outwards the scale rises linearly across it to 1.",
        default_text="S(1) − S(min_speed_scale)",
    )
    min_speed_scale: float = option(
        0.1,
        exclusive_minimum=0,
        maximum=1,
        description="The slowest the guard lets the arm run before it stops it.",
    )
    scale_step: float = option(
        0.05,
        exclusive_minimum=0,
        maximum=0.5,
        description="Scales change in steps of this; a higher scale needs a whole step "
        "of room (hysteresis, so the robot is not re-planned on every sample).",
    )


@dataclass(frozen=True)
class SeparationVerdict:
    """What the guard says at one instant."""

    separation_m: float
    """From the hand point to the arm's surface (negative inside it); inf without an arm
    near or with no hand ever seen."""
    protective_m: float
    """S at the commanded scale."""
    speed_scale: float
    """The scale the arm may run at (the minimum while stopped: it resumes slowly)."""
    stop: bool
    text: str
    """What the log says: ``separation 0.32 m < 0.41 m``."""


class SeparationGuard:
    """Speed and separation monitoring of one arm against one tracked hand."""

    def __init__(
        self,
        settings: SeparationSettings,
        geometry: RobotGeometry,
        *,
        resume_after_s: float,
        hand_lost_s: float,
        now: float,
    ) -> None:
        self.settings = settings
        self._geometry = geometry
        self._resume_after_s = resume_after_s
        self._hand_lost_s = hand_lost_s
        self._scale = 1.0
        self._stopped = False
        self._clear_since: float | None = None
        self._last_hand: np.ndarray | None = None
        self._last_hand_t = now
        self._snapshot: tuple[float, np.ndarray, np.ndarray] | None = None
        self._approach_m_s = 0.0

    @property
    def stopped(self) -> bool:
        return self._stopped

    @property
    def approach_m_s(self) -> float:
        """v_r as last estimated: the arm's fastest speed towards the hand, m/s."""
        return self._approach_m_s

    # ------------------------------------------------------------------ the formula

    def protective_distance(self, scale: float, approach_m_s: float) -> float:
        """S at speed scale ``scale`` with the arm approaching at ``approach_m_s``."""
        s = self.settings
        if s.stopping_scales_with_speed:
            t_s, b = scale * s.stopping_time_s, scale * scale * s.stopping_distance_m
        else:
            t_s, b = s.stopping_time_s, s.stopping_distance_m
        return (
            s.hand_speed_m_s * (s.reaction_time_s + t_s)
            + approach_m_s * s.reaction_time_s
            + b
            + s.intrusion_m
        )

    # ------------------------------------------------------------------ assessing

    def assess(self, now: float, hand: tuple[float, float, float] | None) -> SeparationVerdict:
        """The verdict for the hand at ``hand`` (None: no valid sample) at ``now``."""
        starts, ends, radii = _arrays(self._geometry.arm_capsules())
        previous, self._snapshot = self._snapshot, (now, starts, ends)
        if hand is not None:
            self._last_hand, self._last_hand_t = np.asarray(hand, dtype=float), now
        age = now - self._last_hand_t
        if age + 1e-9 >= self._hand_lost_s:
            return self._lost()
        if self._last_hand is None:  # the run just started: lost only after hand_lost_s
            return SeparationVerdict(math.inf, math.inf, self._scale, False, "no hand seen yet")
        point = self._last_hand
        separation = _separation(point, starts, ends, radii)
        # A dropout shorter than hand_lost_s: the hand may have come v_h closer since.
        separation -= self.settings.hand_speed_m_s * age
        if previous is not None and now > previous[0]:
            self._approach_m_s = _approach_speed(point, previous, (now, starts, ends))
        full_speed_approach = self._approach_m_s / max(self._scale, 1e-6)
        protective = self.protective_distance(self._scale, self._approach_m_s)
        if self._stopped:
            return self._while_stopped(now, separation, full_speed_approach)
        if separation < protective:
            return self._stop(now, separation, protective)
        self._scale = self._allowed(separation, full_speed_approach)
        text = (f"separation {separation:.2f} m: speed {100 * self._scale:.0f} %"
                if self._scale < 1.0 else f"separation {separation:.2f} m: clear")
        return SeparationVerdict(separation, protective, self._scale, False, text)

    def _allowed(self, separation: float, full_speed_approach: float) -> float:
        """The scale the separation allows, quantised to ``scale_step`` with hysteresis.

        The ramp runs from ``k_min`` at ``S(k_min) + m`` to 1 at ``S(k_min) + m + band``,
        ``m = v_h·T_r`` being how far the hand comes while the next assessment and its
        slow-down take effect: the arm is slowed *before* the protective distance of its
        present speed is reached, so a steady approach slows it and only a faster one
        (or a hand appearing close) stops it."""
        s = self.settings
        k_min = s.min_speed_scale
        low = self.protective_distance(k_min, k_min * full_speed_approach)
        low += s.hand_speed_m_s * s.reaction_time_s
        band = s.slow_band_m
        if band is None:
            band = self.protective_distance(1.0, full_speed_approach) - low
            band += s.hand_speed_m_s * s.reaction_time_s
        raw = k_min + (1.0 - k_min) * (separation - low) / max(band, 1e-6)
        raw = min(1.0, max(k_min, raw))
        stepped = max(k_min, math.floor(raw / s.scale_step + 1e-9) * s.scale_step)
        if raw >= 1.0 - 1e-9:
            stepped = 1.0
        if stepped < self._scale or stepped >= self._scale + s.scale_step - 1e-9:
            return round(stepped, 6)
        return self._scale

    def _stop(self, now: float, separation: float, protective: float) -> SeparationVerdict:
        self._stopped, self._clear_since = True, None
        self._scale = self.settings.min_speed_scale
        return SeparationVerdict(
            separation, protective, self._scale, True,
            f"separation {separation:.2f} m < {protective:.2f} m",
        )

    def _while_stopped(
        self, now: float, separation: float, full_speed_approach: float
    ) -> SeparationVerdict:
        """Stopped: resume once the separation allowed the slowest speed for the resume
        time (the arm stands, so it does not approach)."""
        k = self.settings.min_speed_scale
        needed = self.protective_distance(k, 0.0)
        if separation < needed:
            self._clear_since = None
            return SeparationVerdict(
                separation, needed, k, True, f"separation {separation:.2f} m < {needed:.2f} m"
            )
        if self._clear_since is None:
            self._clear_since = now
        if now - self._clear_since + 1e-9 < self._resume_after_s:
            return SeparationVerdict(
                separation, needed, k, True,
                f"separation {separation:.2f} m ≥ {needed:.2f} m, resume timer running",
            )
        self._stopped, self._clear_since, self._scale = False, None, k
        self._scale = self._allowed(separation, full_speed_approach)
        return SeparationVerdict(
            separation, needed, self._scale, False,
            f"separation {separation:.2f} m: resumed at {100 * self._scale:.0f} %",
        )

    def _lost(self) -> SeparationVerdict:
        """No valid hand for ``hand_lost_s``: stop, whatever the last separation was."""
        self._stopped, self._clear_since = True, None
        self._scale = self.settings.min_speed_scale
        text = (f"hand lost: no hand data for {self._hand_lost_s:g} s"
                if self._last_hand is not None else "no hand seen yet")
        return SeparationVerdict(-math.inf, math.inf, self._scale, True, text)


# ---------------------------------------------------------------------- geometry


def _arrays(capsules: Sequence[Capsule]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    starts = np.array([c[0] for c in capsules], dtype=float).reshape(-1, 3)
    ends = np.array([c[1] for c in capsules], dtype=float).reshape(-1, 3)
    radii = np.array([c[2] for c in capsules], dtype=float)
    return starts, ends, radii


def _closest(
    point: np.ndarray, starts: np.ndarray, ends: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """For each segment: the parameter u in [0, 1] of its point closest to ``point``, and
    that point."""
    axis = ends - starts
    length2 = np.einsum("ij,ij->i", axis, axis)
    u = np.einsum("ij,ij->i", point - starts, axis) / np.where(length2 > 0, length2, 1.0)
    u = np.clip(np.where(length2 > 0, u, 0.0), 0.0, 1.0)
    return u, starts + u[:, None] * axis


def _separation(
    point: np.ndarray, starts: np.ndarray, ends: np.ndarray, radii: np.ndarray
) -> float:
    """From ``point`` to the nearest capsule surface; negative inside one; inf: no arm."""
    if len(radii) == 0:
        return math.inf
    _, nearest = _closest(point, starts, ends)
    return float(np.min(np.linalg.norm(point - nearest, axis=1) - radii))


def _approach_speed(
    point: np.ndarray,
    before: tuple[float, np.ndarray, np.ndarray],
    now: tuple[float, np.ndarray, np.ndarray],
) -> float:
    """The arm's fastest speed towards ``point``, m/s: for each capsule, the velocity of
    its point closest to the hand (from the two snapshots' end velocities) along the line
    to the hand; the largest over the arm, never below 0 (an arm moving away)."""
    (t0, s0, e0), (t1, s1, e1) = before, now
    if s0.shape != s1.shape or len(s1) == 0:
        return 0.0
    dt = t1 - t0
    u, nearest = _closest(point, s1, e1)
    velocity = ((1.0 - u)[:, None] * (s1 - s0) + u[:, None] * (e1 - e0)) / dt
    towards = point - nearest
    distance = np.linalg.norm(towards, axis=1)
    unit = towards / np.where(distance > 1e-9, distance, 1.0)[:, None]
    return max(0.0, float(np.max(np.einsum("ij,ij->i", velocity, unit))))
