"""The fake controller's arm and pendant program: joint moves, runtime state, slider.

A program is a loop over waypoints: each is a ``movej`` (a straight line in joint space
at a constant leading-axis speed, scaled by the speed slider), a dwell, then the next.
Before each move the program writes the waypoint's target index into an output int
register, as the pendant snippet in the README does. Pausing decelerates linearly over
``pause_decel_s`` (runtime state 3, then 4), as a real program pause does. The speed
the arm runs at (``speed_scaling``) follows the slider (``target_speed_fraction``) at
:data:`SLIDER_RATE_PER_S`, as a controller ramps it, so a slider change mid-move slows
the arm down gradually instead of at once.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

STOPPING, STOPPED, PLAYING, PAUSING, PAUSED, RESUMING = range(6)
TRANSITION_S = 0.02
"""How long the fake stays in ``resuming`` or ``stopping``."""
SLIDER_RATE_PER_S = 4.0
"""How fast the effective speed follows the slider: from 100 % to 20 % in 0.2 s."""


@dataclass
class ProgramConfig:
    waypoints: list[list[float]] = field(default_factory=list)
    targets: list[int] = field(default_factory=list)
    """Register value written before the move to each waypoint (default: its index)."""
    register: int | None = None
    speed_rad_s: float = 1.0
    dwell_s: float = 0.2
    autoplay: bool = False
    pause_decel_s: float = 0.05
    start_paused: bool = False
    """Start with the program paused mid-way (runtime state 4), as after a pause."""


class ProgramSim:
    """The arm and its program. Every method takes the lock: servers call it from threads."""

    def __init__(self, q: Sequence[float], program: ProgramConfig) -> None:
        self.lock = threading.RLock()
        self.program = program
        self.q = [float(v) for v in q]
        self.qd = [0.0] * len(self.q)
        self.runtime_state = STOPPED
        self.safety_mode = 1
        self.slider = 1.0
        self.speed_scaling = 1.0
        """The fraction the arm really runs at: follows ``slider`` gradually."""
        self.registers: dict[int, int] = {}
        self._index = 0
        self._dwell_left = 0.0
        self._moving = False
        self._in_state_s = 0.0
        if program.autoplay or program.start_paused:
            self._start_program()
            if program.start_paused:
                self.runtime_state = PAUSED

    # ------------------------------------------------------------------ commands

    def play(self) -> bool:
        with self.lock:
            if self.safety_mode != 1:
                return False
            if self.runtime_state == STOPPED:
                self._start_program()
                return True
            if self.runtime_state in (PAUSED, PAUSING):
                self._enter(RESUMING)
                return True
            return False

    def pause(self) -> bool:
        with self.lock:
            if self.runtime_state in (PLAYING, RESUMING):
                self._enter(PAUSING)
                return True
            return False

    def stop(self) -> bool:
        with self.lock:
            if self.runtime_state == STOPPED:
                return False
            self._enter(STOPPING)
            return True

    def set_joints(self, q: Sequence[float]) -> None:
        """Freedrive: the arm is where the hand put it."""
        with self.lock:
            self.q = [float(v) for v in q]
            self.qd = [0.0] * len(self.q)

    # ------------------------------------------------------------------ time

    def step(self, dt: float) -> None:
        with self.lock:
            self._in_state_s += dt
            gap = self.slider - self.speed_scaling
            self.speed_scaling += max(-SLIDER_RATE_PER_S * dt, min(SLIDER_RATE_PER_S * dt, gap))
            state = self.runtime_state
            factor = 1.0
            if state == PAUSING:
                decel = max(self.program.pause_decel_s, 1e-6)
                factor = max(0.0, 1.0 - self._in_state_s / decel)
                if self._in_state_s >= decel:
                    self._enter(PAUSED)
                    factor = 0.0
            elif state == RESUMING and self._in_state_s >= TRANSITION_S:
                self._enter(PLAYING)
            elif state == STOPPING and self._in_state_s >= TRANSITION_S:
                self._enter(STOPPED)
            if self.runtime_state in (PLAYING, RESUMING, PAUSING) and factor > 0.0:
                self._advance(dt, factor)
            else:
                self.qd = [0.0] * len(self.q)

    def _advance(self, dt: float, factor: float) -> None:
        waypoints = self.program.waypoints
        if not waypoints:
            self.qd = [0.0] * len(self.q)
            return
        if not self._moving:
            self.qd = [0.0] * len(self.q)
            self._dwell_left -= dt * factor
            if self._dwell_left <= 0.0:
                self._index = (self._index + 1) % len(waypoints)
                self._begin_move()
            return
        target = waypoints[self._index]
        delta = [t - q for t, q in zip(target, self.q, strict=True)]
        span = max(abs(d) for d in delta)
        speed = self.program.speed_rad_s * self.speed_scaling * factor
        step = speed * dt
        if span <= step or span == 0.0:
            self.q = list(target)
            self.qd = [0.0] * len(self.q)
            self._moving = False
            self._dwell_left = self.program.dwell_s
            return
        self.q = [q + d / span * step for q, d in zip(self.q, delta, strict=True)]
        self.qd = [d / span * speed for d in delta]

    # ------------------------------------------------------------------ internals

    def _start_program(self) -> None:
        self._index = 0
        self._enter(PLAYING)
        if self.program.waypoints:
            self._begin_move()

    def _begin_move(self) -> None:
        self._moving = True
        program = self.program
        if program.register is not None:
            targets = program.targets or list(range(len(program.waypoints)))
            self.registers[program.register] = targets[self._index % len(targets)]

    def _enter(self, state: int) -> None:
        self.runtime_state = state
        self._in_state_s = 0.0
