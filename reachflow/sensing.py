"""The sensing half of a run, on its own: the sensor, its clock, and its hand samples.

``reachflow run`` (and ``reachflow record``, which is a run with a tap on the sensor)
wires this into the tracker; ``reachflow teach areas`` uses it alone, ``teach frame``
its frames alone, ``teach base`` with the robot. So every command builds the sensor
(and the pose model for a frame source) the same way and sees the same samples.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Protocol

from reachflow.clock import Clock, SimulatedClock
from reachflow.components import ComponentContext, ComponentError, PoseModel, Robot, Source
from reachflow.host import PluginHost
from reachflow.perception.frames import Frame
from reachflow.perception.pipeline import FramePipeline
from reachflow.samples import HandSample
from reachflow.services import ServiceDirectory
from reachflow.workcell.model import ComponentConfig, Workcell
from reachflow.workspace import gate_samples


class SensingError(Exception):
    """A sensor or pose model could not be built, opened or read: one line for the user."""


def component_class(host: PluginHost, kind: str, config: ComponentConfig) -> type[Any]:
    cls = host.component_type(kind, config.type)
    if cls is None:  # validation should have caught it; be clear anyway
        raise SensingError(f"{config.yaml_path}.type: no installed {kind} type {config.type!r}")
    return cls


def build_sensor(
    workcell: Workcell, host: PluginHost, services: ServiceDirectory | None = None
) -> tuple[Source, Clock]:
    """The sensor and the clock its data lives on (a replay's is simulated).

    The sensor is built before the clock exists, because it decides the clock; its
    context gets the clock afterwards and its ``emit`` once the caller sets one.
    """
    sensor = component_class(host, "sensor", workcell.sensor)(
        workcell.sensor.options,
        ComponentContext(
            workcell, _UNSET_CLOCK, _emit_unset, "sensor", services or ServiceDirectory()
        ),
    )
    if not isinstance(sensor, Source):
        raise SensingError(f"sensor.type: {workcell.sensor.type!r} is not a sensor type")
    try:
        clock = sensor.make_clock()
    except ComponentError as exc:
        raise SensingError(f"sensor: {exc}") from exc
    sensor.context.clock = clock
    return sensor, clock


def build_pose_model(
    workcell: Workcell, host: PluginHost, sensor: Source, context: ComponentContext
) -> PoseModel | None:
    """The pose model a frame source needs; None for a source of positions."""
    if sensor.produces != "frames":
        return None
    if workcell.pose_model is None:  # validation says so first; this is the backstop
        raise SensingError("sensor: it yields RGB-D frames, so the workcell needs a `pose_model:`")
    return component_class(host, "pose_model", workcell.pose_model)(
        workcell.pose_model.options, context
    )


class SourceTap(Protocol):
    """Sees the sensor's data as it is delivered, before anything uses it, and may end it
    early by returning: ``reachflow record`` is one. For a live frame source it runs on
    the reader thread, so it sees every frame, also those the pose model will skip."""

    def frames(self, frames: Iterator[Frame]) -> Iterator[Frame]: ...

    def samples(self, samples: Iterator[HandSample]) -> Iterator[HandSample]: ...


class HandStream:
    """Hand samples from the sensor: directly, or through the frame pipeline."""

    def __init__(
        self,
        workcell: Workcell,
        sensor: Source,
        pose_model: PoseModel | None,
        clock: Clock,
        emit: Callable[..., Any],
        tap: SourceTap | None = None,
    ) -> None:
        self.sensor = sensor
        self.tap = tap
        self._emit = emit
        self._workspace_m = workcell.tracking.workspace_m
        self.pipeline: FramePipeline | None = None
        if pose_model is not None:
            from reachflow.perception.localize import Localizer

            self.pipeline = FramePipeline(
                sensor,
                pose_model,
                Localizer.from_workcell(workcell),
                latest_first=clock.waits_for_wall_time,
                emit=emit,
                frames=self._frames,
            )

    def _frames(self) -> Iterator[Frame]:
        frames = self.sensor.frames()
        return frames if self.tap is None else self.tap.frames(frames)

    def samples(self) -> Iterator[HandSample | None]:
        """Samples in time order; ``None`` is an idle tick from a quiet live sensor.
        Positions outside the plausible workspace arrive as lost (reachflow.workspace)."""
        return gate_samples(self._raw_samples(), self._workspace_m, self._emit)

    def _raw_samples(self) -> Iterator[HandSample | None]:
        try:
            if self.pipeline is not None:
                yield from self.pipeline.samples()
            elif self.tap is not None:
                yield from self.tap.samples(self.sensor.samples())
            else:
                yield from self.sensor.samples()
        except ComponentError as exc:
            raise SensingError(f"{self.sensor.context.yaml_path}: {exc}") from exc

    def figures(self) -> dict[str, Any]:
        figures = dict(self.sensor.figures())
        if self.pipeline is not None:
            figures.update(self.pipeline.figures())
        return figures


def open_component(stack: contextlib.ExitStack, component: Any) -> None:
    """Open ``component`` and make ``stack`` close it, also when opening fails."""
    stack.callback(component.close)
    try:
        component.open()
    except ComponentError as exc:
        raise SensingError(f"{component.context.yaml_path}: {exc}") from exc


def start_component(component: Any) -> None:
    try:
        component.start()
    except ComponentError as exc:
        raise SensingError(f"{component.context.yaml_path}: {exc}") from exc


@contextlib.contextmanager
def open_hand_stream(
    workcell: Workcell, host: PluginHost, emit: Callable[..., Any]
) -> Iterator[tuple[HandStream, Clock]]:
    """Open and start the workcell's sensor (and pose model) alone, for commands that
    only need hand samples (``teach areas``); ``emit(type, **fields)`` gets its events."""
    with open_sensing(workcell, host, emit) as sensing:
        assert sensing.stream is not None
        yield sensing.stream, sensing.clock


@dataclass
class Sensing:
    """What :func:`open_sensing` opened: the sensor on its clock, its hand samples
    (None when only frames were asked for) and the robot, when asked for."""

    sensor: Source
    clock: Clock
    stream: HandStream | None
    robot: Robot | None


@contextlib.contextmanager
def open_sensing(
    workcell: Workcell,
    host: PluginHost,
    emit: Callable[..., Any],
    *,
    hands: bool = True,
    robot: bool = False,
) -> Iterator[Sensing]:
    """Open and start the workcell's sensor, and with ``hands`` its pose model (a frame
    source's hand samples), and with ``robot`` its robot on the sensor's clock, with the
    robot's services available to the sensor (a simulated camera renders the simulated
    robot's scene). Components open in the run's order and close in reverse."""
    with contextlib.ExitStack() as stack:
        services = ServiceDirectory()
        sensor, clock = build_sensor(workcell, host, services)

        def stamped(type: str, **fields: Any) -> dict[str, Any]:
            event = {"t": clock.now(), "type": type, **fields}
            emit(event)
            return event

        sensor.context.emit = stamped
        pose_model = None
        if hands:
            context = ComponentContext(workcell, clock, stamped, "pose_model")
            pose_model = build_pose_model(workcell, host, sensor, context)
        arm: Robot | None = None
        if robot and workcell.robot is not None:
            config = workcell.robot
            arm = component_class(host, "robot", config)(
                config.options,
                ComponentContext(workcell, clock, stamped, config.yaml_path, services),
            )
            for service in type(arm).provides:
                services.register(service, arm, config.yaml_path)
        components = [c for c in (sensor, pose_model, arm) if c is not None]
        for component in components:
            open_component(stack, component)
        for component in components:
            start_component(component)
            stack.callback(component.stop)
        stream = HandStream(workcell, sensor, pose_model, clock, stamped) if hands else None
        yield Sensing(sensor, clock, stream, arm)


_UNSET_CLOCK = SimulatedClock()


def _emit_unset(type: str, **fields: Any) -> dict[str, Any]:
    raise RuntimeError("a sensor emitted an event before the run gave it a clock")
