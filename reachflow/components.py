"""Base classes for component types that plugins register.

A component type is a class with a ``type_name`` (the workcell's ``type:`` value), a
``kind`` (which workcell key it may appear under) and ``Settings``, the declaration of
its options (:mod:`reachflow.settings`). Its ``options_schema``, the JSON Schema the
host composes into the workcell schema, is derived from ``Settings``, so every option a
user writes is validated, with its line, before anything is opened, and the component
reads ``self.settings``: checked, defaults filled, typed.

Lifecycle, in the order the host calls it: ``open`` (acquire: files, sockets, devices),
``start`` (begin producing or moving), ``stop``, ``close`` (release). The host closes
what it opened in reverse order, also after an error or Ctrl-C. Heavy imports (torch,
pybullet, mediapipe, ur_rtde) belong in ``open`` or later, never at module import time,
so installing a plugin costs nothing for workcells that do not use it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar

from reachflow.services import ArmSurface, ServiceDirectory, ServiceMissing
from reachflow.settings import Settings, SettingsError

if TYPE_CHECKING:
    from reachflow.clock import Clock
    from reachflow.event_records import EventRecord
    from reachflow.perception.frames import Frame, Keypoint
    from reachflow.samples import HandSample
    from reachflow.workcell.model import Workcell

KINDS = ("sensor", "pose_model", "robot", "task", "output", "predictor")
"""Kinds of component type. All but ``predictor`` are workcell keys that hold a component
(``outputs`` holds a list of ``output`` components); a ``predictor`` is named by
``prediction.method`` and configured by ``prediction.options``."""

Event = dict[str, Any]
EmitFn = Callable[..., Event]
T = TypeVar("T")


@dataclass
class ComponentContext:
    """What the host hands every component it creates."""

    workcell: Workcell
    clock: Clock
    emit: EmitFn
    """``emit(type, **fields)``: publish an event on the run's clock."""
    yaml_path: str
    """Where the component sits in the workcell (``sensor``, ``outputs[1]``), for messages."""
    services: ServiceDirectory = field(default_factory=ServiceDirectory)
    """The run's service providers (:mod:`reachflow.services`); use :meth:`service`."""

    def resolve(self, path: str | Path) -> Path:
        """Relative paths in a workcell resolve against the workcell file's folder."""
        return self.workcell.resolve(path)

    def service(self, service: type[T]) -> T:
        """The run's provider of ``service``, a class the component lists in ``needs``.

        Available from ``start()`` on. Validation has checked that exactly one component
        provides it, so this fails only for a service the type forgot to declare.
        """
        try:
            return self.services.get(service, self.yaml_path)
        except ServiceMissing as exc:
            raise ComponentError(str(exc)) from None

    def optional_service(self, service: type[T]) -> T | None:
        """The provider of a service listed in ``wants``, or None when the run has none."""
        return self.services.find(service)


class ComponentError(Exception):
    """A component could not do its job for a reason the user can act on.

    The message is shown as one line, prefixed with the component's place in the
    workcell; say what went wrong and what to do about it.
    """


class Component:
    """Base of every component type."""

    type_name: ClassVar[str] = ""
    kind: ClassVar[str] = ""
    Settings: ClassVar[type[Settings]] = Settings
    """The type's options, declared once; a nested ``class Settings(Settings)``."""
    options_schema: ClassVar[dict[str, Any]] = Settings.json_schema()
    """Derived from ``Settings`` when a class declares it. The escape hatch, for a type
    written without ``Settings``: a raw JSON Schema here. Its options then reach the
    component as given, in ``self.options`` (a dict), and ``self.settings`` is empty."""
    raw_options: ClassVar[bool] = False
    """True for a type that gives a raw ``options_schema`` instead of ``Settings``."""
    description: ClassVar[str] = ""

    provides: ClassVar[tuple[type, ...]] = ()
    """Services (:mod:`reachflow.services`) this component offers to the others of a run;
    the component itself implements them."""
    needs: ClassVar[tuple[type, ...]] = ()
    """Services the component cannot work without: validation fails unless exactly one
    component of the workcell provides each."""
    wants: ClassVar[tuple[type, ...]] = ()
    """Services the component uses when the run has them (``context.optional_service``)."""
    consumes: ClassVar[tuple[str, ...]] = ()
    """Event types delivered to :meth:`observe`, in the run's order (``"*"``: all)."""
    emits: ClassVar[tuple[str, ...]] = ()
    """Event types the component itself emits (for ``reachflow graph`` and the docs)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        own = cls.__dict__
        if "Settings" in own:
            if "options_schema" in own:
                raise TypeError(
                    f"{cls.__qualname__}: declare Settings or options_schema, not both"
                )
            cls.options_schema = cls.Settings.json_schema()
            cls.raw_options = False
        elif "options_schema" in own:
            cls.raw_options = True

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        self.context = context
        if self.raw_options:
            self.options = dict(options)
            self.settings: Settings = Settings()
            return
        try:
            self.settings = type(self).Settings.from_options(options)
        except SettingsError as exc:
            raise ComponentError(str(exc)) from None

    def open(self) -> None:
        """Acquire resources. Raise :class:`ComponentError` with advice on failure."""

    def start(self) -> None:
        """Begin work; called after every component is open."""

    def stop(self) -> None:
        """Stop work; called before any component is closed."""

    def close(self) -> None:
        """Release resources; must be safe to call after a failed ``open``."""

    def observe(self, event: EventRecord) -> None:
        """An event of a type listed in ``consumes`` (a typed record,
        :mod:`reachflow.event_records`); called on the run's thread, after the core's
        own subscribers and before the outputs. Keep it fast."""


class Source(Component):
    """A sensor or replay: produces hand samples (or frames for a pose model).

    The run builds the sensor first and asks it for the clock (:meth:`make_clock`); then
    it reads :meth:`samples` (or :meth:`frames`) to the end, advancing the clock to each
    sample's time before handing the sample on, so every timer due by then (a robot's
    simulation steps, the resume and perception-lost timers) has fired.

    **Closed-loop sources.** A simulated operator that reacts to the robot advances the
    simulated clock itself, ``self.context.clock.advance_to(t)``, before it computes and
    yields the sample at ``t``: then the robot's simulation has run up to that instant,
    and the sample reflects the scene as it is at ``t``. Yield samples in time order; the
    run's own advance to ``t`` is then a no-op. Such a source declares the services it
    acts on in ``needs`` (a :class:`~reachflow.services.RobotScene`, a
    :class:`~reachflow.services.TaskView`) and gets them in :meth:`start`.
    """

    kind = "sensor"
    produces: ClassVar[str] = "positions"
    """``positions`` (HandSample directly) or ``frames`` (RGB-D frames for a pose model)."""

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.produces = self.produces_for(options)

    @classmethod
    def produces_for(cls, options: Mapping[str, Any]) -> str:
        """What an instance with these options produces; a type whose options decide it
        (``replay`` of a CSV or of a bag) overrides this. Validation uses it to ask for a
        ``pose_model`` exactly when frames need one."""
        return cls.produces

    def make_clock(self) -> Clock:
        """The clock this source's data lives on: simulated for replays, wall for devices."""
        from reachflow.clock import WallClock

        return WallClock()

    def samples(self) -> Iterator[HandSample]:
        """Yield hand samples in time order; return when the data ends (``positions``)."""
        raise NotImplementedError

    def frames(self) -> Iterator[Frame]:
        """Yield RGB-D frames in time order; return when the data ends (``frames``).

        A live device blocks until its next frame and never returns by itself. When the
        device delivers nothing, emit a ``sensor`` event (``status="lost"``, a message
        that says what to check), keep retrying, and emit ``status="recovered"`` when
        frames come back; the supervisor pauses the robot once hand samples stop. The run may
        call this from a reader thread: events a source emits are handed to the run's
        thread, in order.
        """
        raise NotImplementedError

    def figures(self) -> dict[str, Any]:
        """Figures for the run's summary, read once when the run ends: counts a user
        needs to trust the data (frames delivered, paired, dropped, reconnects …). Keys
        must not clash with the core's (docs/events.md lists them); values JSON-ready."""
        return {}

    def span(self) -> tuple[float, float] | None:
        """(first, last) time of the data, when known before it is read (a replay, a
        simulated session), for the progress shown on a terminal; None for a live
        sensor. Called after ``open()``."""
        return None


class PoseModel(Component):
    """Finds one body keypoint (default: the right wrist) in an RGB frame.

    Load the network in ``open`` (heavy imports there, never at module import). ``detect``
    is called once per processed frame, in time order, so a model may track between
    frames; it returns ``None`` when the keypoint is not visible or its confidence is
    below the model's threshold: no keypoint is better than a wrong one.
    """

    kind = "pose_model"

    def detect(self, frame: Frame) -> Keypoint | None:
        raise NotImplementedError


class Output(Component):
    """A subscriber to the event stream.

    The host registers every output instance as a pluggy plugin for the run, so an output
    implements ``reachflow_event(event)`` (and optionally ``reachflow_run_end(summary)``)
    with the ``hookimpl`` marker, exactly like a plugin would.
    """

    kind = "output"

    def figures(self) -> dict[str, Any]:
        """Figures for the run's summary, read once when the run ends (before ``stop``):
        what a user needs to trust the output (events a slow sink dropped …). Prefix the
        keys with the type's name; a key the core already has is ignored."""
        return {}

    def files_written(self) -> list[Path]:
        """The files this output wrote for the user, once closed: ``reachflow run`` lists
        them at the end so nobody has to guess where the plot went."""
        return []


@dataclass(frozen=True)
class RobotStatus:
    """What a robot reports: its state, the joint state it is heading into, and why."""

    state: str
    """``idle``, ``moving``, ``stopping`` (decelerating after a pause), ``paused``, ``lost``."""
    target: str | None = None
    motion: str | None = None
    reason: str = ""


class Robot(Component):
    """A robot backend. The run's robot supervisor is its only caller.

    The backend moves through named joint states of the workcell's joint-state library,
    reports changes through the listener the supervisor installs, and must fail towards
    pausing: a lost link is reported as state ``lost`` and never resumes by itself.
    """

    kind = "robot"
    joint_count: ClassVar[int] = 6
    supports_speed_scale: ClassVar[bool] = False
    """True for a backend that implements :meth:`set_speed_scale` (the distance guard and
    slowing on predicted reaches need one; validation and the supervisor ask this)."""

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self._listener: Callable[[RobotStatus], None] | None = None

    def set_listener(self, listener: Callable[[RobotStatus], None]) -> None:
        self._listener = listener

    def notify(self, status: RobotStatus) -> None:
        """Backends call this whenever state, target or motion changes."""
        if self._listener is not None:
            self._listener(status)

    def execute(self, motion: str, waypoints: Sequence[str]) -> None:
        """Start moving through ``waypoints`` (joint-state names), in order."""
        raise NotImplementedError

    def pause(self) -> None:
        """Stop as quickly as is comfortable (decelerate, do not protective-stop)."""
        raise NotImplementedError

    def resume(self) -> None:
        """Continue the interrupted motion towards the same target."""
        raise NotImplementedError

    def retreat(self, motion: str, joint_state: str) -> None:
        """Give up the present motion and go to ``joint_state`` as fast as allowed (the
        supervisor's ``yield``). Backends that cannot leave ``supports_retreat`` False and
        the supervisor pauses instead."""
        raise NotImplementedError

    supports_retreat: ClassVar[bool] = False

    @classmethod
    def surface_for(cls, options: Mapping[str, Any]) -> ArmSurface | None:
        """The arm's surface as this type would place it, from its options alone (for
        ``critical_map: auto``, at validation); None when the type does not know it."""
        return None

    def status(self) -> RobotStatus:
        raise NotImplementedError

    def set_speed_scale(self, scale: float) -> None:
        """Run at ``scale`` (0 < scale ≤ 1) of the configured speed from now on, 1 restores.

        A change mid-motion must be smooth (the arm decelerates or accelerates to the new
        speed within its limits, it does not jump); the scale persists across motions,
        pauses and resumes until changed. Backends that can do this set
        :attr:`supports_speed_scale`; this default refuses, with a message that says so.
        """
        raise ComponentError(
            f"the {self.type_name or type(self).__name__} robot cannot scale its speed; "
            "use a robot type that can (kinematic, pybullet, ur-rtde in supervise mode)"
        )

    def figures(self) -> dict[str, Any]:
        """Backend figures for the run's summary (a simulator: ``contacts`` …)."""
        return {}


def checked_speed_scale(scale: float) -> float:
    """``scale`` as a float in (0, 1], or ValueError: a zero scale is a pause in disguise
    (and a UR slider at 0 has been reported to protective-stop), so it is refused."""
    value = float(scale)
    if not (0.0 < value <= 1.0) or value != value:
        raise ValueError(f"speed scale {scale!r}: give a fraction above 0 and at most 1")
    return value


@dataclass(frozen=True)
class MotionRequest:
    """A task's request: move the robot through these joint states."""

    name: str
    waypoints: tuple[str, ...]
    purpose: str = ""


class Task(Component):
    """Decides what the robot does next.

    ``next_motion`` is called whenever the robot is idle; returning None leaves it idle
    (the supervisor asks again after ``poll_s``). A task that reads operator signals
    lists the event types in ``consumes`` and gets them in :meth:`observe`, after the
    hold policy has seen them.
    """

    kind = "task"
    poll_s: ClassVar[float] = 0.1

    def next_motion(self, now: float) -> MotionRequest | None:
        raise NotImplementedError

    def figures(self) -> dict[str, Any]:
        """Task figures for the run's summary (``tasks_completed`` …)."""
        return {}
