"""Sensor type ``pybullet-operator``: the operator's side of the quality-control task, in
closed loop with the ``pybullet`` robot and the ``quality-control`` supervisor.

Unlike the ``simulated-operator`` source, which plans a whole session when it opens,
this operator decides as the run goes, on the run's clock: it rests in a neutral area,
and when the supervisor believes a product waits in a station's in slot it reaches
there (after a reaction time), takes it, returns to neutral, inspects it, waits until
the station's out slot is empty, places it there and returns. Reaches are the core
model's minimum-jerk paths (:func:`reachflow.simulate.paths.plan_reach`), so every
reach is shaped and timed a little differently.

Two things keep the loop honest:

- The supervisor learns about take and place only from the ``area`` events the tracker
  makes of the *observed* samples (its existing signal rule); this operator never tells
  it anything. A reach the sensor misses is a signal the supervisor misses: the
  operator then sees the product still "waiting" and reaches again, as a person
  re-signalling would.
- :meth:`samples` yields what a Kinect pipeline would report (irregular rate, jitter,
  dropout bursts, depth outliers; :mod:`reachflow.simulate.sensor`), never the ground
  truth, which goes only into the PyBullet scene (``robot.set_hand``) where the
  hand–robot distance and contacts are measured.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Literal

from reachflow.api import (
    ComponentError,
    HandSample,
    Range,
    Settings,
    SimulatedSensorSettings,
    Source,
    StationView,
    TaskView,
    option,
    range_problems,
)
from reachflow_pybullet.scene import PyBulletScene

if TYPE_CHECKING:
    import numpy as np

    from reachflow.api import Area, Clock, Frame, OperatorParams, Timer

TYPE_NAME = "pybullet-operator"
WAIT_S = 0.2
"""How long the operator rests before looking again when there is nothing to do."""


class Camera(Settings):
    """The ``camera`` option: a simulated Kinect v1 watching the operator."""

    fps: float = option(
        15.0,
        exclusive_minimum=0,
        maximum=30,
        description="Frames per simulated second (a Kinect v1 gives 30).",
    )
    intrinsics: Literal["kinect-v1", "fov"] = option(
        "kinect-v1",
        description="`kinect-v1`: the registered Kinect's pinhole (fx = fy = 525); `fov`: "
        "square pixels from the 43 degree vertical field of view.",
    )
    glove_rgb: tuple[int, int, int] = option(
        (230, 20, 20),
        minimum=0,
        maximum=255,
        description="Colour of the hand's sphere as rendered, 0-255.",
    )


class PyBulletOperatorSettings(SimulatedSensorSettings):
    """The options of a ``pybullet-operator``: the simulated operator's knobs, and these."""

    duration_s: float = option(
        180.0,
        exclusive_minimum=0,
        description="Simulated seconds the operator works; then the data ends.",
    )
    hand_radius_m: float = option(
        0.045,
        exclusive_minimum=0,
        description="Radius of the hand's sphere in the PyBullet scene, metres.",
    )
    neutral: str | None = option(
        None,
        description="The area where the operator rests and inspects (default: N if "
        "there is one, else the first non-critical area).",
    )
    step_s: float = option(
        0.02,
        exclusive_minimum=0,
        description="How often the operator decides and moves the hand in the scene "
        "(simulated seconds).",
    )
    reaction_s: Range = option(
        (0.15, 0.5),
        minimum=0,
        description="Delay between a product appearing in an in slot and the reach for it, "
        "seconds [low, high]; default [0.15, 0.5].",
    )
    inspect_margin_s: Range = option(
        (0.5, 2.0),
        minimum=0,
        description="Time spent inspecting beyond the station's inspect_s, seconds "
        "[low, high]; default [0.5, 2.0].",
    )
    impatience: float = option(
        0.7,
        minimum=0,
        maximum=1,
        description="Chance that the operator reaches into a slot the robot is "
        "heading for instead of waiting for it: for the product the robot is bringing "
        "to an in slot, or to put an inspected product into the out slot the robot is "
        "about to clear. Once per robot motion. 0: a perfectly polite operator.",
    )
    early_wait_s: Range = option(
        (0.5, 2.0),
        minimum=0,
        description="How long an impatient operator keeps the hand in a slot waiting for "
        "the robot before giving up and returning to neutral, seconds [low, high]; default "
        "[0.5, 2.0].",
    )
    camera: Camera | None = option(
        None,
        description="See the operator through a simulated Kinect v1 instead of as "
        "positions: the sensor yields 640x480 RGB-D frames rendered from the workcell's "
        "`frame:` pose, and the workcell needs a `pose_model:` (e.g. `{type: "
        "colour-marker}`: the hand wears a glove of `glove_rgb`).",
        default_text="none: hand positions",
    )
    absent: bool = option(
        False,
        description="No operator at the bench: the hand rests in the neutral area "
        "and never reaches (the reference for the robot's idle time).",
    )

    def problems(self) -> Iterator[str]:
        yield from super().problems()
        yield from range_problems({
            "reaction_s": self.reaction_s,
            "inspect_margin_s": self.inspect_margin_s,
            "early_wait_s": self.early_wait_s,
        })


@dataclass(frozen=True)
class Segment:
    """One piece of the hand's ground-truth path: a reach or a dwell, from ``t0``."""

    path: Any
    """A :class:`ReachPath` or :class:`DwellPath` (both have ``at(t)`` and ``duration``)."""
    t0: float
    area: str
    """The area the hand is in when the segment ends."""

    @property
    def t_end(self) -> float:
        return self.t0 + self.path.duration

    def at(self, t: float) -> np.ndarray:
        return self.path.at(t - self.t0)[0]


class PyBulletOperator(Source):
    """A simulated operator doing the quality-control task beside the pybullet robot."""

    type_name = TYPE_NAME
    kind = "sensor"
    produces = "positions"
    needs = (PyBulletScene, TaskView)
    description = (
        "A simulated operator doing the quality-control task in closed loop with the "
        "pybullet robot and the quality-control supervisor, seen through a Kinect-like "
        "sensor (irregular rate, jitter, dropouts, depth outliers)."
    )
    Settings = PyBulletOperatorSettings
    settings: PyBulletOperatorSettings

    @classmethod
    def produces_for(cls, options: Mapping[str, Any]) -> str:
        camera = cls.Settings.from_options(options).camera
        return "frames" if camera is not None else "positions"

    def make_clock(self) -> Clock:
        from reachflow.api import SimulatedClock

        return SimulatedClock(pace=1.0 if self.settings.realtime else None)

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        import numpy as np

        workcell = self.context.workcell
        settings = self.settings
        self.params: OperatorParams = settings.in_frame(workcell.frame)
        self._tempted_by: int | None = None
        """The robot motion the operator last weighed reaching in early for (once each)."""
        self.neutral = self._neutral_area()
        operator_seed, sensor_seed = np.random.SeedSequence(settings.seed).spawn(2)
        self._rng = np.random.default_rng(operator_seed)
        self._sensor_rng = np.random.default_rng(sensor_seed)
        self.robot: PyBulletScene | None = None
        self.task: TaskView | None = None
        self.segment: Segment | None = None
        self._plan: deque[tuple[str, Any]] = deque()
        self._early_t = 0.0
        self._timer: Timer | None = None

    def _neutral_area(self) -> str:
        areas = self.context.workcell.areas
        name = self.settings.neutral
        if name is not None:
            if name not in areas:
                raise ComponentError(
                    f"neutral: no area {name!r}; areas: {', '.join(areas)} (name one of them)"
                )
            return str(name)
        if "N" in areas:
            return "N"
        for area in areas.values():
            if not area.critical:
                return area.name
        raise ComponentError(
            "neutral: the workcell has no non-critical area for the operator to rest in; "
            "add one (areas: {N: {center: ..., radius: ..., height: ...}})"
        )

    def start(self) -> None:
        # Validation made sure the workcell has a pybullet robot and a quality-control task.
        robot = self.robot = self.context.service(PyBulletScene)
        self.task = self.context.service(TaskView)
        camera = self.settings.camera
        if camera is None:
            robot.add_hand(self.settings.hand_radius_m)
        else:
            robot.add_hand(self.settings.hand_radius_m, camera.glove_rgb)
        now = self.context.clock.now()
        area = self._area(self.neutral)
        from reachflow.api import endpoint_in

        self._dwell(endpoint_in(area, self._rng), now, WAIT_S)
        self._step()
        if self._timer is None:
            self._timer = self.context.clock.call_every(self.settings.step_s, self._step)

    def stop(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    # ------------------------------------------------------------------ observations

    def samples(self) -> Iterator[HandSample]:
        """What the sensor reports, up to ``duration_s``; never the ground truth."""
        import numpy as np

        from reachflow.api import add_jitter, add_outliers, dropout_mask, sample_times

        if self.robot is None:
            raise ComponentError("the pybullet operator was not started")
        params, rng = self.params, self._sensor_rng
        t_start = self.context.clock.now()
        times = t_start + sample_times(self.settings.duration_s, rng, params)
        lost = dropout_mask(times - t_start, rng, params)
        areas = list(self.context.workcell.areas.values())
        for t, missing in zip(times, lost, strict=True):
            t = float(t)
            # Move the scene (robot, operator, hand) to this instant first: the sample is
            # of the hand where it is now.
            self.context.clock.advance_to(t)
            if missing:
                yield HandSample(t, None, 0.0)
                continue
            noisy = add_jitter(self.hand_at(t)[None, :], rng, params)
            noisy, _ = add_outliers(noisy, np.zeros(1, dtype=bool), areas, rng, params)
            yield HandSample(t, tuple(float(v) for v in noisy[0]), 1.0)

    def frames(self) -> Iterator[Frame]:
        """What the simulated Kinect sees, at ``camera.fps``, up to ``duration_s``."""
        from reachflow.api import KINECT_V1, SensorPose
        from reachflow_pybullet.camera import KinectCamera

        if self.robot is None:
            raise ComponentError("the pybullet operator was not started")
        camera = self.settings.camera or Camera()
        pose = SensorPose.from_frame_key(self.context.workcell.frame)
        kinect = KinectCamera(
            self.robot.client,
            pose.position,
            pose.rpy_deg,
            intrinsics=KINECT_V1 if camera.intrinsics == "kinect-v1" else None,
        )
        period = 1.0 / camera.fps
        t_start = self.context.clock.now()
        for seq in range(int(self.settings.duration_s / period) + 1):
            t = t_start + seq * period
            self.context.clock.advance_to(t)
            self._step()  # the hand where it is at the instant of the frame
            yield replace(kinect.capture(t), seq=seq)

    def hand_at(self, t: float) -> np.ndarray:
        """The ground-truth hand position at ``t`` (workcell frame, metres)."""
        self._update(t)
        assert self.segment is not None
        return self.segment.at(t)

    # ------------------------------------------------------------------ behaviour

    def _step(self) -> None:
        now = self.context.clock.now()
        position = self.hand_at(now)
        assert self.robot is not None
        self.robot.set_hand(position)

    def _update(self, now: float) -> None:
        """Start the segments that begin by ``now``; each starts where the last one ended."""
        assert self.segment is not None
        while now >= self.segment.t_end:
            self._next(self.segment.t_end)

    def _next(self, t: float) -> None:
        """The current segment ended at ``t``: start the next planned one or decide anew."""
        assert self.segment is not None and self.task is not None
        if not self._plan:
            self._decide(t)
        action, value = self._plan.popleft()
        here = self.segment.at(self.segment.t_end)
        if action == "reach":
            self._reach(here, value, t)
        elif action == "dwell":
            self._dwell(here, t, value)
        elif action == "await_out_slot":
            station: StationView = value
            if station.out_slot and not self._tempted(station.out_state):
                # The robot has not collected the last product yet: wait for it.
                self._plan.appendleft((action, value))
                self._dwell(here, t, WAIT_S)
            else:
                self._plan.extendleft(reversed(self._place_steps(station)))
                self._next_now(t)
        elif action == "placed_or_retry":
            station = value
            if station.inspecting_since is not None:
                # The supervisor saw no place (the slot was still full, or the sensor
                # missed the reach): the product is still in hand, try again.
                self._plan.appendleft(("await_out_slot", station))
            self._next(t)
        elif action == "took_or_back":
            station = value
            if station.inspecting_since is not None and station.inspecting_since >= self._early_t:
                # The robot put the product down before the hand got there: it was taken.
                self._plan.extendleft(reversed(self._after_take_steps(station)))
            else:  # too early: nothing there yet, back to neutral to wait
                self._plan.appendleft(("reach", self.neutral))
            self._next(t)

    def _next_now(self, t: float) -> None:
        """Start the head of the plan at ``t`` (used after a decision that takes no time)."""
        action, value = self._plan.popleft()
        assert self.segment is not None
        here = self.segment.at(self.segment.t_end)
        if action == "reach":
            self._reach(here, value, t)
        else:
            self._dwell(here, t, float(value))

    def _decide(self, t: float) -> None:
        """At neutral with empty hands: take a waiting product, or rest a moment.

        An impatient operator does not always wait for the product to be put down: seeing
        the robot bring one to a free station, they may reach for it straight away, and
        either find it there (a take) or not yet (back to neutral, and try again).
        """
        assert self.task is not None
        rng = self._rng
        if self.settings.absent:
            self._plan.append(("dwell", WAIT_S))
            return
        waiting = [s for s in self.task.stations if s.in_slot]
        if waiting:
            station = waiting[int(rng.integers(len(waiting)))]
            self._plan.extend(
                [
                    ("dwell", float(rng.uniform(*self.settings.reaction_s))),
                    ("reach", station.in_area),
                    ("dwell", float(rng.uniform(*self.params.dwell_s))),  # take
                    *self._after_take_steps(station),
                ]
            )
            return
        coming = [s for s in self.task.stations if s.free and self._tempted(s.in_state)]
        if coming:
            station = coming[0]
            self._early_t = t
            self._plan.extend(
                [
                    ("dwell", float(rng.uniform(*self.settings.reaction_s))),
                    ("reach", station.in_area),
                    ("dwell", float(rng.uniform(*self.settings.early_wait_s))),  # wait for it there
                    ("took_or_back", station),
                ]
            )
            return
        self._plan.append(("dwell", WAIT_S))

    def _after_take_steps(self, station: StationView) -> list[tuple[str, Any]]:
        """Back to neutral with the product, inspect it, and put it into the out slot."""
        inspect_s = station.inspect_s + float(self._rng.uniform(*self.settings.inspect_margin_s))
        return [("reach", self.neutral), ("dwell", inspect_s), ("await_out_slot", station)]

    def _place_steps(self, station: StationView) -> list[tuple[str, Any]]:
        return [
            ("reach", station.out_area),
            ("dwell", float(self._rng.uniform(*self.params.dwell_s))),  # place
            ("reach", self.neutral),
            ("placed_or_retry", station),
        ]

    def _tempted(self, joint_state: str) -> bool:
        """Whether the operator reaches in now for the slot the robot is heading for.

        Only while the robot heads for ``joint_state`` (what a person sees), and decided
        once per robot motion, with probability ``impatience``.
        """
        assert self.robot is not None
        status = self.robot.status()
        if status.state == "idle" or joint_state not in (status.target, self.robot.destination):
            return False
        motion = self.robot.motion_number
        if self._tempted_by == motion:
            return False
        self._tempted_by = motion
        return bool(self._rng.uniform() < self.settings.impatience)

    def _reach(self, start: np.ndarray, target_name: str, t: float) -> None:
        from reachflow.api import endpoint_in, plan_reach

        assert self.segment is not None
        origin, target = self._area(self.segment.area), self._area(target_name)
        others = [
            a for a in self.context.workcell.areas.values()
            if a.name not in (origin.name, target.name)
        ]
        end = endpoint_in(target, self._rng)
        path = plan_reach(origin, target, start, end, others, self._rng, self.params)
        self.segment = Segment(path, t, target_name)

    def _dwell(self, point: np.ndarray, t: float, duration: float) -> None:
        from reachflow.api import plan_dwell

        name = self.segment.area if self.segment is not None else self.neutral
        dwell = plan_dwell(self._area(name), point, self._rng, self.params)
        self.segment = Segment(replace(dwell, duration=max(duration, 1e-3)), t, name)

    def _area(self, name: str) -> Area:
        return self.context.workcell.areas[name]
