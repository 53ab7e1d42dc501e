"""The run graph: instantiate a workcell's components, wire them, run, and shut down.

Order of things, and why:

1. Components are created and opened in the order outputs, sensor, robot, task, so the
   outputs see everything and close last. An :class:`contextlib.ExitStack` closes what
   was opened, in reverse, also after an error or Ctrl-C.
2. The sensor chooses the clock (a replay runs on simulated time). The tracker, the
   dispatcher's timers and the robot simulation all run on that one clock.
3. Each sample advances the clock (firing timers due before it), then goes to the
   tracker; the tracker's events reach the dispatcher, the task, the judge and the
   outputs through one ordered event bus.
4. At the end (data ended, Ctrl-C, error) the dispatcher pauses the robot first, then a
   ``summary`` event is published, then components stop and close.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from reachflow.components import (
    Component,
    ComponentContext,
    Event,
    Robot,
    Task,
)
from reachflow.dispatcher import DISPATCHER_KEY, Dispatcher
from reachflow.evaluation import Judge
from reachflow.events import EventBus
from reachflow.host import PluginHost
from reachflow.prediction import Predictor, make_predictor
from reachflow.sensing import (
    HandStream,
    SensingError,
    SourceTap,
    build_pose_model,
    build_sensor,
    component_class,
    open_component,
    start_component,
)
from reachflow.tracker import Tracker
from reachflow.workcell.model import Workcell


@dataclass
class RunOptions:
    """How to run a workcell, beyond what the file says."""

    predict: bool = True
    """False (``--no-predict``): predictions are made and logged but never pause the robot."""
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


class RunError(Exception):
    """The run could not start or had to stop; the message says why and what to do."""


class _SummaryCollector:
    """Counts what the summary reports from the event stream itself."""

    def __init__(self) -> None:
        self.samples = 0
        self.lost = 0
        self.reaches = 0
        self.learnt = 0
        self.predictions = 0
        self.contacts = 0
        self.min_distance_m: float | None = None
        self.first_t: float | None = None
        self.last_t: float | None = None

    def observe(self, event: Event) -> None:
        kind = event["type"]
        if kind == "hand":
            self.samples += 1
            if event["position"] is None:
                self.lost += 1
            if self.first_t is None:
                self.first_t = event["t"]
            self.last_t = event["t"]
        elif kind == "motion":
            self.reaches += 1
            self.learnt += bool(event["learnt"])
        elif kind == "prediction" and event["target"] is not None:
            self.predictions += 1
        elif kind == "contact":
            self.contacts += 1
            d = float(event["distance_m"])
            self.min_distance_m = d if self.min_distance_m is None else min(self.min_distance_m, d)

    def figures(self) -> dict[str, Any]:
        duration = (self.last_t - self.first_t) if self.first_t is not None else 0.0
        figures: dict[str, Any] = {
            "samples": self.samples,
            "lost_samples": self.lost,
            "duration_s": round(duration or 0.0, 3),
            "reaches": self.reaches,
            "learnt": self.learnt,
            "predictions": self.predictions,
        }
        if self.contacts:
            # Only backends that measure proximity (a simulator) emit contacts; a zero
            # from a run that cannot see them would read as "no contacts happened".
            figures["contacts"] = self.contacts
            figures["min_distance_m"] = self.min_distance_m
        return figures


class Run:
    """One execution of a workcell."""

    def __init__(self, workcell: Workcell, host: PluginHost, options: RunOptions | None = None):
        self.workcell = workcell
        self.host = host
        self.options = options or RunOptions()
        self.summary: Event | None = None
        self.predictor: Predictor | None = None
        self.judge: Judge | None = None

    def execute(self) -> Event:
        """Run to the end of the data (or Ctrl-C) and return the ``summary`` event."""
        try:
            with contextlib.ExitStack() as stack:
                return self._execute(stack)
        except SensingError as exc:
            raise RunError(str(exc)) from exc

    # ------------------------------------------------------------------ wiring

    def _execute(self, stack: contextlib.ExitStack) -> Event:
        wc, opts, pm = self.workcell, self.options, self.host.pm

        def publish(event: Event) -> None:
            pm.hook.reachflow_event(event=event)

        # The sensor decides the clock (a replay runs on simulated time), so it is built
        # first and handed the bus once it exists.
        shared: dict[str, Any] = {}
        sensor, clock = build_sensor(wc, self.host, shared)
        bus = EventBus(clock, publish)
        emit = bus.emit
        sensor.context.emit = emit

        def context(yaml_path: str) -> ComponentContext:
            return ComponentContext(wc, clock, emit, yaml_path, shared)

        outputs: list[Component] = []
        if opts.use_outputs:
            for cfg in wc.outputs:
                cls = component_class(self.host, "output", cfg)
                outputs.append(cls(cfg.options, context(cfg.yaml_path)))
        declared = {
            wc.resolve(cfg.options["path"]).resolve()
            for cfg in (wc.outputs if opts.use_outputs else ())
            if cfg.type == "event-log"
        }
        for path in opts.event_logs:
            if path.resolve() in declared:
                continue  # the workcell already writes this log: one writer per file
            cls = self.host.component_type("output", "event-log")
            if cls is None:
                raise RunError("no event-log output type is installed (the built-in plugin failed)")
            outputs.append(cls({"path": str(path.resolve())}, context("--events")))

        pose_model = build_pose_model(wc, self.host, sensor, context("pose_model"))

        robot: Robot | None = None
        task: Task | None = None
        if opts.use_robot and wc.robot is not None:
            robot_cls = component_class(self.host, "robot", wc.robot)
            robot = robot_cls(wc.robot.options, context("robot"))
        if opts.use_robot and wc.task is not None:
            task = component_class(self.host, "task", wc.task)(wc.task.options, context("task"))

        # Open in order; ExitStack closes in reverse, also on error.
        components = [
            *outputs, sensor, *(c for c in (pose_model, robot, task) if c is not None)
        ]
        for component in components:
            open_component(stack, component)
        for output in outputs:
            name = f"output:{output.context.yaml_path}"
            pm.register(output, name=name)
            stack.callback(_unregister, pm, output)

        self.predictor = self._make_predictor()
        dispatcher = Dispatcher(
            wc, robot, task, clock, emit, act_on_predictions=opts.predict
        )
        shared[DISPATCHER_KEY] = dispatcher  # the task reads its holds to redirect
        collector = _SummaryCollector()
        judge = self.judge = Judge(wc.areas)
        bus.subscribe(collector.observe)
        bus.subscribe(judge.observe)
        bus.subscribe(dispatcher.observe)
        if task is not None:
            bus.subscribe(task.observe)
        save = self._library_saver()
        tracker = Tracker(
            wc,
            self.predictor,
            clock,
            emit,
            learn=wc.prediction.learn == "online",
            on_learnt=save,
        )

        stream = HandStream(wc, sensor, pose_model, clock, emit, opts.tap)
        started: list[Component] = []
        interrupted = False
        ended_by = "data ended"
        try:
            for component in components:
                start_component(component)
                started.append(component)
            pm.hook.reachflow_run_start(workcell=wc, options={"predict": opts.predict})
            dispatcher.start()
            for sample in stream.samples():
                if sample is None:  # a live sensor is quiet: let timers fire meanwhile
                    clock.advance_to(clock.now())
                    continue
                clock.advance_to(sample.t)
                tracker.observe(sample)
        except KeyboardInterrupt:
            interrupted = True
            ended_by = "interrupted"
        except BaseException:
            dispatcher.shutdown("error")
            for component in reversed(started):
                with contextlib.suppress(Exception):
                    component.stop()
            raise
        dispatcher.shutdown(ended_by)
        figures = {
            "ended_by": ended_by,
            "method": self.predictor.method if self.predictor else None,
            "predict": opts.predict,
            **collector.figures(),
            **_judged(judge.figures()),
            **dispatcher.figures(),
            **(robot.figures() if robot is not None else {}),
            **stream.figures(),
        }
        if self.predictor is not None:
            figures["library_classes"] = len(self.predictor.library)
        summary = emit("summary", **figures)
        pm.hook.reachflow_run_end(summary=summary)
        for component in reversed(started):
            component.stop()
        self.summary = summary
        if interrupted:
            summary["interrupted"] = True
        return summary

    def _make_predictor(self) -> Predictor:
        cfg = self.workcell.prediction
        if self.options.method is not None or not self.options.use_library_file:
            from dataclasses import replace

            cfg = replace(
                cfg,
                method=self.options.method or cfg.method,
                library=cfg.library if self.options.use_library_file else None,
            )
        return make_predictor(self.host, cfg, self.workcell.areas)

    def _library_saver(self) -> Callable[[], None] | None:
        path = self.workcell.prediction.library
        if path is None or not (self.options.use_library_file and self.options.save_library):
            return None

        def save() -> None:
            assert self.predictor is not None
            self.predictor.library.save(path)

        return save


def _unregister(pm: Any, plugin: object) -> None:
    if pm.is_registered(plugin):
        pm.unregister(plugin)


def _judged(figures: dict[str, Any]) -> dict[str, Any]:
    """The judge's rates go into the summary; its per-reach records and its own reach
    count (the tracker's ``reaches`` is the one reported) stay out."""
    return {k: v for k, v in figures.items() if not isinstance(v, list) and k != "reaches"}


def run_workcell(workcell: Workcell, host: PluginHost, options: RunOptions | None = None) -> Event:
    return Run(workcell, host, options).execute()
