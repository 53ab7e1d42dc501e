"""The run graph: the one place that builds a workcell's run, wires it, runs it and ends it.

A hand sample's path, in eight named steps (docs/architecture.md draws it):

1. **sensor** yields a sample (or an RGB-D frame) on the run's clock;
2. **pose model** finds the wrist pixel in a frame;
3. **localizer** turns pixel + depth into a point in the workcell frame;
4. **tracker** places the point in a key-area or in a reach, and emits ``hand``/``area``;
5. **predictor** updates the reach's decision; the tracker emits it as ``prediction``;
6. **event bus** delivers each event, in order, to its subscribers (below);
7. **hold policy** turns the operator's events into holds on joint states;
8. **robot supervisor** pauses, resumes or starts the **robot** backend (Dashboard
   ``pause`` on a UR) so that it never heads into a held area.

The wiring is data. Events reach, in this order: the summary's counts, the judge, the
robot supervisor (each with the types in its ``consumes``), then the task, sensor, pose
model, robot and outputs when their type declares ``consumes`` (typed records, in
``observe``), then the outputs (every event as a dict, through ``reachflow_event``).
:data:`CORE_STAGES` says what each core stage consumes and produces, and every component
type declares its own (``consumes``, ``emits``, ``provides``, ``needs``). ``reachflow
graph WORKCELL`` prints it from the workcell alone, before anything is opened
(:func:`describe`).

Lifecycle: components are built in the order outputs, sensor, pose model, robot, task,
opened in that order and closed in reverse, also after an error or Ctrl-C, so outputs
see everything and close last. :meth:`RunGraph.finish` ends every run that started: it
pauses the robot first, waits for the learner's fits in flight and saves the library
(``reachflow.learner``), emits the ``summary`` (with ``ended_by`` and ``interrupted``),
calls ``reachflow_run_end`` and stops the components, also after an error or Ctrl-C.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from reachflow.components import (
    Component,
    ComponentContext,
    Event,
    Output,
    PoseModel,
    Robot,
    Source,
    Task,
)
from reachflow.evaluation import Judge
from reachflow.events import EventBus
from reachflow.host import PluginHost
from reachflow.learner import Learner, SaveFn
from reachflow.library_file import check_library_file, write_library
from reachflow.prediction import Predictor, make_predictor
from reachflow.sensing import (
    HandStream,
    SourceTap,
    build_pose_model,
    build_sensor,
    component_class,
    open_component,
    start_component,
)
from reachflow.separation import SeparationGuard, SeparationSettings
from reachflow.services import (
    HoldView,
    RobotGeometry,
    ServiceDirectory,
    TargetBelief,
    service_name,
)
from reachflow.summary import StreamCounts, judged_figures
from reachflow.supervisor import RobotSupervisor
from reachflow.tracker import Tracker
from reachflow.workcell.guard_check import guard_robot_problem
from reachflow.workcell.model import ComponentConfig, Workcell

if TYPE_CHECKING:
    from reachflow.progress import RunProgress

# --------------------------------------------------------------------------- the wiring

TRACKER_EVENTS = ("hand", "area", "motion", "prediction")
"""What the tracker emits for the samples it is given."""

@dataclass(frozen=True)
class Node:
    """One stage of the run, as ``reachflow graph`` shows it."""

    name: str
    """Where it sits in the workcell (``sensor``, ``outputs[0]``), or the core stage."""
    type: str
    """Its component type, or ``core``."""
    consumes: tuple[str, ...] = ()
    produces: tuple[str, ...] = ()
    provides: tuple[str, ...] = ()
    needs: tuple[str, ...] = ()
    wants: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _events(types: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(f"event:{t}" for t in types)


CORE_STAGES: dict[str, Node] = {
    "localizer": Node("localizer", "core", ("keypoints", "frames"), ("hand samples",)),
    "tracker": Node(
        "tracker", "core", ("hand samples", "decisions"),
        ("reach samples", "completed motions", *_events(TRACKER_EVENTS)),
    ),
    "predictor": Node(
        "predictor", "core", ("reach samples", "completed motions"), ("decisions",),
        wants=(service_name(TargetBelief),),
    ),
    "supervisor": Node(
        "supervisor", "core",
        (*_events(RobotSupervisor.consumes), "motion requests", "robot status"),
        ("robot commands", "event:robot", "event:warning"),
        provides=(service_name(HoldView),),
    ),
    "supervisor without a robot": Node(
        "supervisor", "core", _events(RobotSupervisor.consumes),
        provides=(service_name(HoldView),),
    ),
    "judge": Node("judge", "core", _events(Judge.consumes), ("verdicts",)),
    "summary": Node("summary", "core", ("event:*",), ("event:summary",)),
}
"""The core's own stages: what each consumes and produces."""


def component_node(name: str, cls: type[Component], produces: str | None = None) -> Node:
    """A workcell component's node, from what its type declares."""
    consumes: list[str] = list(_events(cls.consumes))
    outputs: list[str] = list(_events(cls.emits))
    if issubclass(cls, Source):
        outputs.insert(0, "frames" if produces == "frames" else "hand samples")
    elif issubclass(cls, PoseModel):
        consumes.insert(0, "frames")
        outputs.insert(0, "keypoints")
    elif issubclass(cls, Robot):
        consumes.insert(0, "robot commands")
        outputs.insert(0, "robot status")
    elif issubclass(cls, Task):
        outputs.insert(0, "motion requests")
    elif cls.kind == "output":
        consumes = ["event:*"]
    return Node(
        name,
        cls.type_name,
        tuple(consumes),
        tuple(outputs),
        tuple(service_name(s) for s in cls.provides),
        tuple(service_name(s) for s in cls.needs),
        tuple(service_name(s) for s in cls.wants),
    )


def describe(workcell: Workcell, host: PluginHost) -> list[Node]:
    """The run graph of ``workcell``, in the order a hand sample meets it, from the
    workcell and the installed types alone (nothing is built or opened)."""
    sensor_cls = component_class(host, "sensor", workcell.sensor)
    produces = sensor_cls.produces_for(workcell.sensor.options)
    nodes = [component_node("sensor", sensor_cls, produces)]
    if produces == "frames" and workcell.pose_model is not None:
        nodes.append(
            component_node("pose_model", component_class(host, "pose_model", workcell.pose_model))
        )
        nodes.append(CORE_STAGES["localizer"])
    supervisor = "supervisor" if workcell.robot is not None else "supervisor without a robot"
    nodes += [CORE_STAGES["tracker"], CORE_STAGES["predictor"], CORE_STAGES[supervisor]]
    for key in ("robot", "task"):
        config: ComponentConfig | None = getattr(workcell, key)
        if config is not None:
            nodes.append(component_node(key, component_class(host, key, config)))
    nodes += [CORE_STAGES["judge"], CORE_STAGES["summary"]]
    for config in workcell.outputs:
        nodes.append(component_node(config.yaml_path, component_class(host, "output", config)))
    return nodes


# --------------------------------------------------------------------------- running


@dataclass
class RunOptions:
    """How to run a workcell, beyond what the file says."""

    predict: bool = True
    """False (``--no-predict``): predictions are made and logged but never pause the robot."""
    guard: bool | None = None
    """The distance guard: None as the workcell says (``guard:``), True on (``--guard
    distance``: the workcell's guard options, or the defaults), False off."""
    event_logs: list[Path] = field(default_factory=list)
    """Extra event logs (``--events``), in addition to the workcell's outputs."""
    method: str | None = None
    """Override ``prediction.method`` (evaluation compares methods on the same data)."""
    use_library_file: bool = True
    """False: start from an empty in-memory library and never write the file (evaluation)."""
    save_library: bool = True
    """False: read the library file but leave it as it was (comparing runs)."""
    use_outputs: bool = True
    use_robot: bool = True
    tap: SourceTap | None = None
    """Sees the sensor's data before anything else does (``reachflow record``)."""
    progress: RunProgress | None = None
    """Shows the run's progress (the CLI gives one when stderr is a terminal)."""
    observers: list[object] = field(default_factory=list)
    """Plugin objects that receive the run's hooks beside the outputs (the CLI's console
    reporter, a benchmark's memory sampler)."""
    learner_process: bool = False
    """True: fits (and saves) run in a child process (``reachflow.fit_worker``), off
    the sample thread's GIL; False: on the learner's thread. The thread is the default
    by measurement on a busy 2-core machine (benchmarks/bench_busy_session.py): since
    fits got cheap (15-40 ms) the child, competing for the two cores, gave replays
    10-25 % slower and live stalls no shorter (p99 2.8-3.6 ms against 1.9-2.0 ms, the
    longest 12 ms against 7-11 ms). With cores to spare, or a fit that holds the GIL
    for long, the child is the one to take."""


class RunError(Exception):
    """The run could not start or had to stop; the message says why and what to do."""


class RunGraph:
    """One run of a workcell: built, opened, run and finished in that order.

    Use as a context manager: leaving it closes every opened component in reverse.
    """

    def __init__(self, workcell: Workcell, host: PluginHost, options: RunOptions) -> None:
        self.workcell = workcell
        self.host = host
        self.options = options
        self.services = ServiceDirectory()
        self._stack = contextlib.ExitStack()
        self._started: list[Component] = []
        self._components: list[Component] = []
        self.predictor: Predictor | None = None
        self.judge = Judge(workcell.areas, workcell.reactions.pause_probability)
        self.summary: Event | None = None
        self.learner: Learner | None = None
        self.outputs: list[Component] = []

    def __enter__(self) -> RunGraph:
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()

    # ------------------------------------------------------------------ building

    def build(self) -> None:
        """Construct every stage, open the components and connect them."""
        wc, opts = self.workcell, self.options
        # The sensor decides the clock (a replay runs on simulated time), so it is built
        # first and gets the bus's emit once the bus exists.
        sensor, clock = build_sensor(wc, self.host, self.services)
        self.clock = clock
        self.bus = EventBus(clock, self.host.publish)
        sensor.context.emit = self.bus.emit
        self.sensor = sensor
        outputs = self._build_outputs() if opts.use_outputs else []
        outputs += self._extra_event_logs()
        self.outputs = outputs
        self.pose_model = build_pose_model(wc, self.host, sensor, self._context("pose_model"))
        self.robot: Robot | None = None
        self.task: Task | None = None
        if opts.use_robot and wc.robot is not None:
            self.robot = self._build("robot", wc.robot)
        if opts.use_robot and wc.task is not None:
            self.task = self._build("task", wc.task)
        self._components = [
            *outputs, sensor, *(c for c in (self.pose_model, self.robot, self.task) if c)
        ]
        for component in self._components:
            open_component(self._stack, component)
        for output in outputs:
            self._stack.enter_context(
                self.host.attached(output, f"output:{output.context.yaml_path}")
            )
        for index, observer in enumerate(opts.observers):
            self._stack.enter_context(self.host.attached(observer, f"observer:{index}"))
        self._connect()

    def _context(self, yaml_path: str) -> ComponentContext:
        return ComponentContext(self.workcell, self.clock, self.bus.emit, yaml_path, self.services)

    def _build(self, kind: str, config: ComponentConfig) -> Any:
        cls = component_class(self.host, kind, config)
        return cls(config.options, self._context(config.yaml_path))

    def _build_outputs(self) -> list[Component]:
        return [self._build("output", config) for config in self.workcell.outputs]

    def _extra_event_logs(self) -> list[Component]:
        """``--events`` logs, except those the workcell writes already (one writer each)."""
        wc = self.workcell
        declared = {
            wc.resolve(config.options["path"]).resolve()
            for config in (wc.outputs if self.options.use_outputs else ())
            if config.type == "event-log"
        }
        logs: list[Component] = []
        for path in self.options.event_logs:
            if path.resolve() in declared:
                continue
            cls = self.host.component_type("output", "event-log")
            if cls is None:
                raise RunError("no event-log output type is installed (the built-in plugin failed)")
            logs.append(cls({"path": str(path.resolve())}, self._context("--events")))
        return logs

    def _connect(self) -> None:
        """Make the core stages and subscribe them, in the order the module docstring
        gives."""
        wc, opts = self.workcell, self.options
        self.predictor = self._make_predictor()
        for component in self._components:
            for service in type(component).provides:
                self.services.register(service, component, component.context.yaml_path)
        self.predictor.use_belief(self.services.find(TargetBelief))
        self.supervisor = RobotSupervisor(
            wc, self.robot, self.task, self.clock, self.bus.emit,
            act_on_predictions=opts.predict, guard=self._make_guard(),
            geometry=self.services.find(RobotGeometry),
        )
        self.counts = StreamCounts()
        self.services.register(HoldView, self.supervisor, "the robot supervisor")
        self.bus.subscribe(self.counts.observe, StreamCounts.consumes)
        self.bus.subscribe(self.judge.observe, Judge.consumes)
        self.bus.subscribe(self.supervisor.observe, RobotSupervisor.consumes)
        for component in (self.task, self.sensor, self.pose_model, self.robot, *self.outputs):
            if component is not None and type(component).consumes:
                self.bus.subscribe(component.observe, type(component).consumes)
        self.learner = Learner(
            self.predictor, self.bus.emit,
            in_step=self.clock.simulated, save=self._library_saver(),
            process=opts.learner_process,
        )
        self._stack.callback(self.learner.close)  # the worker stops, whatever happens
        self.tracker = Tracker(
            wc, self.predictor, self.clock, self.bus.emit,
            learn=wc.prediction.learn == "online", learner=self.learner,
        )
        self.stream = HandStream(
            wc, self.sensor, self.pose_model, self.clock, self.bus.emit, opts.tap
        )

    def _make_guard(self) -> SeparationGuard | None:
        """The distance guard when the workcell or ``--guard`` asks for one."""
        wc, wanted = self.workcell, self.options.guard
        if wanted is False or (wanted is None and wc.guard is None):
            return None
        robot = self.robot
        problem = guard_robot_problem(robot)
        if problem is not None:
            raise RunError(f"--guard distance: {problem}" if wc.guard is None else problem)
        return SeparationGuard(
            wc.guard or SeparationSettings(),
            robot,  # type: ignore[arg-type]  # it provides RobotGeometry (checked above)
            resume_after_s=wc.resume_after_s,
            hand_lost_s=wc.tracking.hand_lost_s,
            now=self.clock.now(),
        )

    def _make_predictor(self) -> Predictor:
        cfg = self.workcell.prediction
        if self.options.method is not None or not self.options.use_library_file:
            cfg = dataclasses.replace(
                cfg,
                method=self.options.method or cfg.method,
                library=cfg.library if self.options.use_library_file else None,
            )
        if cfg.library is not None:
            check_library_file(cfg.library)
        return make_predictor(self.host, cfg, self.workcell.areas)

    def _library_saver(self) -> SaveFn | None:
        """Writes the learner's snapshots to the workcell's library file (beside the
        sample path: a partial, so that it can run in the learner's child process)."""
        path = self.workcell.prediction.library
        if path is None or not (self.options.use_library_file and self.options.save_library):
            return None
        return functools.partial(write_library, path)

    def files_written(self) -> list[Path]:
        """What the run wrote for the user, once closed: the library, then each output's."""
        path = self.workcell.prediction.library
        saved = self.learner is not None and self.learner.saved and path is not None
        files = [path] if saved else []
        for output in self.outputs:
            files += output.files_written() if isinstance(output, Output) else []
        return files

    # ------------------------------------------------------------------ running

    def run(self) -> Event:
        """Start, feed every sample to the tracker until the data ends, and finish.

        Ctrl-C ends the run like the end of the data does (``ended_by: interrupted``);
        any other error finishes the run with the robot paused and is raised again.
        """
        ended_by, error = "data ended", None
        try:
            self._start()
            self._pump()
        except KeyboardInterrupt:
            ended_by = "interrupted"
        except BaseException as exc:
            ended_by, error = "error", exc
        summary = self.finish(ended_by, error)
        if error is not None:
            raise error
        return summary

    def _start(self) -> None:
        for component in self._components:
            start_component(component)
            self._started.append(component)
        self.host.run_started(self.workcell, {"predict": self.options.predict})
        self.supervisor.start()

    def _pump(self) -> None:
        clock, tracker, progress = self.clock, self.tracker, self.options.progress
        if progress is not None:
            progress.start(self.sensor.span())
        for sample in self.stream.samples():
            if sample is None:  # a live sensor is quiet: let timers fire meanwhile
                clock.advance_to(clock.now())
                continue
            clock.advance_to(sample.t)
            tracker.observe(sample)
            if progress is not None:
                progress.advance(sample.t)

    def finish(self, ended_by: str, error: BaseException | None = None) -> Event:
        """End the run: robot paused, ``summary`` emitted, ``reachflow_run_end`` called,
        components stopped. After an error nothing here may hide that error, so failures
        of these steps are then suppressed (the robot is paused first, whatever fails)."""
        if self.options.progress is not None:
            self.options.progress.close()
        self.supervisor.shutdown(ended_by)
        if self.learner is not None:
            with _unless(error is not None):
                self.learner.close()  # fits in flight installed, what was learnt saved
        figures = self._figures(ended_by, error)
        quiet = error is not None
        summary: Event = {"type": "summary", **figures}
        with _unless(quiet):
            summary = self.bus.emit("summary", **figures)
        with _unless(quiet):
            self.host.run_ended(summary)
        for component in reversed(self._started):
            with _unless(quiet):
                component.stop()
        self._started.clear()
        self.summary = summary
        return summary

    def _figures(self, ended_by: str, error: BaseException | None) -> dict[str, Any]:
        figures: dict[str, Any] = {
            "ended_by": ended_by,
            "interrupted": ended_by == "interrupted",
            "method": self.predictor.method if self.predictor else None,
            "predict": self.options.predict,
            **self.counts.figures(),
            **self.tracker.figures(),
            **(self.learner.figures() if self.learner is not None else {}),
            **judged_figures(self.judge.figures()),
            **self.supervisor.figures(),
            **(self.robot.figures() if self.robot is not None else {}),
        }
        for key, value in self.stream.figures().items():
            figures.setdefault(key, value)  # a sensor's figure never hides a core one
        for output in self.outputs:
            for key, value in output.figures().items():
                figures.setdefault(key, value)
        if error is not None:
            figures["error"] = f"{type(error).__name__}: {error}"
        if self.predictor is not None:
            figures["library_classes"] = len(self.predictor.library)
        return figures


def _unless(quiet: bool) -> contextlib.AbstractContextManager[Any]:
    """Suppress errors when ``quiet`` (finishing after an error: the first one counts)."""
    return contextlib.suppress(Exception) if quiet else contextlib.nullcontext()
