# reachflow_walkthrough/operator.py
"""Sensor type ``walk-operator``: a simulated operator in closed loop with a simulated robot.

It works at the quality-control bench. It rests in the neutral area; when the task
believes a product waits in an in slot, it reaches there and takes it, inspects it at
neutral, puts it into that station's out slot once the robot has emptied it, and
comes back. It learns nothing from the task but what a person at the bench would see
(``TaskView``), and the task learns of a take or a place only from the area events the
tracker makes of the samples below: a reach the sensor misses is a take the task
misses, and the operator then finds the product still there and takes it again.

It is a closed-loop source: it advances the run's clock to each sample's time before
it yields the sample, so that the robot, the task and the supervisor have run up to
that instant, and the hand decides on the bench as it is now.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from typing import Any, Protocol

import numpy as np

from reachflow.api import (
    ComponentContext,
    ComponentError,
    HandSample,
    OperatorParams,
    RobotScene,
    SimulatedClock,
    Source,
    TaskView,
    Timer,
    add_jitter,
    dropout_mask,
    endpoint_in,
    option,
    plan_dwell,
    plan_reach,
    sample_times,
)

WAIT_S = 0.2
"""How long the operator rests before looking at the bench again."""
REACTION_S = (0.2, 0.6)
"""Seconds between seeing a product in an in slot and setting off for it."""


class Leg(Protocol):
    """A reach or a dwell (``plan_reach``, ``plan_dwell``): positions ``at`` seconds in."""

    @property
    def duration(self) -> float: ...

    def at(self, t: float) -> np.ndarray: ...


class WalkOperator(Source):
    """Takes products from the in slots, inspects them, puts them into the out slots."""

    type_name = "walk-operator"
    description = "A simulated operator at the quality-control bench, in closed loop (example)."
    needs = (RobotScene, TaskView)  # validation fails unless the workcell provides both

    class Settings(OperatorParams):  # the simulated operator's knobs, and these
        duration_s: float = option(
            25.0, exclusive_minimum=0, description="Simulated seconds the operator works."
        )
        seed: int = option(0, minimum=0, description="Seed of every random draw.")
        neutral: str = option(
            "N", min_length=1, description="The area where the operator rests and inspects."
        )
        hand_radius_m: float = option(
            0.045, exclusive_minimum=0, description="The hand's radius in the scene, metres."
        )
        step_s: float = option(
            0.02, exclusive_minimum=0, description="How often the hand moves in the scene, s."
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        # Two streams, so that changing the sensor's noise leaves the operator's moves alone.
        operator, sensor = np.random.SeedSequence(self.settings.seed).spawn(2)
        self.rng = np.random.default_rng(operator)
        self.sensor_rng = np.random.default_rng(sensor)
        self.scene: RobotScene | None = None
        self.task: TaskView | None = None
        self._timer: Timer | None = None

    def make_clock(self) -> SimulatedClock:
        return SimulatedClock()

    def open(self) -> None:
        areas = self.context.workcell.areas
        if self.settings.neutral not in areas:
            raise ComponentError(
                f"neutral: no area {self.settings.neutral!r}; areas: {', '.join(areas)}"
            )

    def start(self) -> None:
        """Services exist from here on: put the hand into the scene and keep it moving."""
        self.scene = self.context.service(RobotScene)
        self.task = self.context.service(TaskView)
        self.scene.add_hand(self.settings.hand_radius_m)
        self.walk = self._walk()
        self.leg, self.t0 = next(self.walk), self.context.clock.now()
        self._move_hand()
        self._timer = self.context.clock.call_every(self.settings.step_s, self._move_hand)

    def stop(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def samples(self) -> Iterator[HandSample]:
        """What a Kinect-like sensor reports: irregular times, jitter, dropouts."""
        clock, rng, params = self.context.clock, self.sensor_rng, self.settings
        start = clock.now()
        times = start + sample_times(params.duration_s, rng, params)
        lost = dropout_mask(times - start, rng, params)
        for t, missing in zip(times.tolist(), lost.tolist(), strict=True):
            clock.advance_to(t)  # the closed loop: everything runs up to t first
            if missing:
                yield HandSample(t, None, 0.0)
                continue
            x, y, z = add_jitter(self.hand_at(t)[None, :], rng, params)[0].tolist()
            yield HandSample(t, (x, y, z))

    def hand_at(self, t: float) -> np.ndarray:
        """The true hand position at ``t``; the next leg is planned when one ends."""
        while t >= self.t0 + self.leg.duration:
            self.t0 += self.leg.duration
            self.leg = next(self.walk)
        return self.leg.at(t - self.t0)[0]

    def _move_hand(self) -> None:
        assert self.scene is not None
        self.scene.set_hand(self.hand_at(self.context.clock.now()))

    def _walk(self) -> Iterator[Leg]:
        """The hand's path, one leg at a time: a reach to each errand's area, then a stay."""
        areas, rng, params = self.context.workcell.areas, self.rng, self.settings
        area = areas[params.neutral]
        here = endpoint_in(area, rng)
        for name, stay_s in self._errands():
            leg: Leg
            if name != area.name:
                target = areas[name]
                others = [a for a in areas.values() if a.name not in (area.name, name)]
                leg = plan_reach(area, target, here, endpoint_in(target, rng), others, rng,
                                 params)
                yield leg
                area, here = target, leg.at(leg.duration)[0]
            leg = dataclasses.replace(plan_dwell(area, here, rng, params), duration=stay_s)
            yield leg
            here = leg.at(leg.duration)[0]

    def _errands(self) -> Iterator[tuple[str, float]]:
        """Where to go and how long to stay, decided only when the last errand is done."""
        assert self.task is not None
        neutral, rng = self.settings.neutral, self.rng

        def dwell() -> float:
            return float(rng.uniform(*self.settings.dwell_s))

        while True:
            waiting = [s for s in self.task.stations if s.in_slot]
            if not waiting:
                yield neutral, WAIT_S
                continue
            station = waiting[0]
            yield neutral, float(rng.uniform(*REACTION_S))
            yield station.in_area, dwell()  # take the product
            yield neutral, station.inspect_s + dwell()  # inspect it
            while station.out_slot:  # the robot has not collected the last one yet
                yield neutral, WAIT_S
            yield station.out_area, dwell()  # put it back
