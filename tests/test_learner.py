"""Learning beside the sample path (reachflow/learner.py): fits and saves on a worker.

Behaviour, not timing: a fit held on an event shows whether the sample path waited for
it; the thread a fit or a save ran on is recorded; a replay's events are compared.
"""

from __future__ import annotations

import dataclasses
import json
import threading
from pathlib import Path

import numpy as np

from reachflow.clock import SimulatedClock
from reachflow.events import EventBus
from reachflow.graph import RunGraph, RunOptions
from reachflow.learner import Learner
from reachflow.prediction import MotionLibrary, make_predictor
from reachflow.prediction.base import LearningJob
from reachflow.run import Run
from reachflow.samples import HandSample
from reachflow.simulate import simulate_for_workcell
from reachflow.testing import write_bench_workcell
from reachflow.tracker import Tracker
from reachflow.workcell import load_workcell

RELEASE_TIMEOUT_S = 30.0
"""A held fit gives up after this: only reached when a test is about to fail anyway."""


class HeldFits:
    """Wraps a predictor's jobs: each fit records its thread and waits for ``release``."""

    def __init__(self, predictor) -> None:
        self.release = threading.Event()
        self.started = threading.Event()
        self.threads: list[str] = []
        self.released_in_time: list[bool] = []
        plan = predictor.learning_job

        def learning_job(*args) -> LearningJob:
            job = plan(*args)
            if job.fit is None:
                return job
            fit = job.fit

            def held():
                self.threads.append(threading.current_thread().name)
                self.started.set()
                self.released_in_time.append(self.release.wait(RELEASE_TIMEOUT_S))
                return fit()

            return LearningJob(job.origin, job.target, job.new_class, held)

        predictor.learning_job = learning_job


def _samples(workcell, reaches: int, seed: int = 5):
    session = simulate_for_workcell(workcell, reaches=reaches, seed=seed)
    for t, p in zip(session.times, session.positions, strict=True):
        position = None if np.isnan(p).any() else (float(p[0]), float(p[1]), float(p[2]))
        yield HandSample(float(t), position, 1.0 if position else 0.0)


def _in_memory(workcell):
    """The workcell's prediction block without its library file."""
    return dataclasses.replace(workcell.prediction, library=None)


def _tracker(workcell, host, *, in_step: bool, save=None):
    clock = SimulatedClock()
    events: list[dict] = []
    bus = EventBus(clock)
    bus.subscribe(lambda record: events.append(record.as_dict()))
    predictor = make_predictor(host, _in_memory(workcell), workcell.areas)
    learner = Learner(predictor, bus.emit, in_step=in_step, save=save)
    tracker = Tracker(workcell, predictor, clock, bus.emit, learner=learner)
    return tracker, learner, predictor, clock, events


def _feed(tracker, clock, samples) -> None:
    for sample in samples:
        clock.advance_to(sample.t)
        tracker.observe(sample)


# --------------------------------------------------------------------------- live


def test_a_live_sample_path_goes_on_deciding_while_a_fit_runs(bench_workcell, host):
    tracker, learner, predictor, clock, events = _tracker(bench_workcell, host, in_step=False)
    held = HeldFits(predictor)
    _feed(tracker, clock, _samples(bench_workcell, reaches=8))
    # every sample was processed while the first fit was still held on the worker
    assert held.started.wait(RELEASE_TIMEOUT_S) and not held.release.is_set()
    assert held.threads and all(name == "reachflow-learner" for name in held.threads)
    assert threading.current_thread().name not in held.threads
    motions = [e for e in events if e["type"] == "motion"]
    assert len(motions) >= 6
    after_first = [e for e in events if e["type"] == "area" and e["t"] > motions[0]["t"]]
    assert len(after_first) >= 10  # the hand went on being tracked
    assert len(predictor.library) == 0  # nothing installed while the fit is held
    held.release.set()
    learner.close()
    assert all(held.released_in_time)
    assert len(predictor.library) == len({(m["origin"], m["target"]) for m in motions})


def test_live_planning_counts_a_class_still_being_fitted_as_known(bench_workcell, host):
    tracker, learner, predictor, clock, events = _tracker(bench_workcell, host, in_step=False)
    held = HeldFits(predictor)
    _feed(tracker, clock, _samples(bench_workcell, reaches=10))
    learnt = [(e["origin"], e["target"]) for e in events if e["type"] == "motion" and e["learnt"]]
    assert len(learnt) == len(set(learnt))  # a class is new once, fitted or not
    held.release.set()
    learner.close()
    classes = {c.key: c for c in predictor.library}
    reaches = {}
    for e in events:
        if e["type"] == "motion":
            reaches[(e["origin"], e["target"])] = reaches.get((e["origin"], e["target"]), 0) + 1
    # the refits planned while earlier fits were held built on them: every reach counted
    assert {k: c.reaches for k, c in classes.items()} == reaches


# --------------------------------------------------------------------------- in step


def test_a_replay_waits_for_the_fits_a_reach_reads_before_it_begins(bench_workcell, host):
    tracker, learner, predictor, clock, _ = _tracker(bench_workcell, host, in_step=True)
    seen: list[tuple[set, set]] = []
    learnt: set[tuple[str, str]] = set()
    begin = predictor.begin_reach

    def begin_reach(origin, *args):
        installed = {c.key for c in predictor.library.from_origin(origin)}
        seen.append(({k for k in learnt if k[0] == origin}, installed))
        begin(origin, *args)

    predictor.begin_reach = begin_reach
    emit = tracker._emit

    def counting_emit(kind, **fields):
        if kind == "motion" and fields.get("learnt"):
            learnt.add((fields["origin"], fields["target"]))
        return emit(kind, **fields)

    tracker._emit = counting_emit
    _feed(tracker, clock, _samples(bench_workcell, reaches=10))
    learner.close()
    assert len(learnt) >= 3
    # at every reach's start, every class from its origin learnt so far was installed
    assert all(wanted <= installed for wanted, installed in seen)
    assert any(wanted for wanted, _ in seen)


def _run_log(folder: Path, host, name: str) -> list[dict]:
    log = folder / f"{name}.jsonl"
    workcell = load_workcell(folder / "bench.yaml", host)
    (folder / "motions.npz").unlink(missing_ok=True)
    Run(workcell, host, RunOptions(event_logs=[log])).execute()
    return [json.loads(line) for line in log.read_text().splitlines()]


def test_a_replay_with_the_worker_gives_the_same_events_every_time(tmp_path: Path, host):
    write_bench_workcell(tmp_path)
    first, second = _run_log(tmp_path, host, "a"), _run_log(tmp_path, host, "b")
    assert first == second
    assert any(e["type"] == "motion" and e["learnt"] for e in first)


def test_a_replay_with_the_worker_gives_the_events_of_learning_inline(bench_workcell, host):
    events = {}
    for in_step_thread in (True, False):
        clock = SimulatedClock()
        log: list[dict] = []
        bus = EventBus(clock)
        bus.subscribe(lambda record, log=log: log.append(record.as_dict()))
        predictor = make_predictor(host, _in_memory(bench_workcell), bench_workcell.areas)
        learner = Learner(predictor, bus.emit, in_step=True, thread=in_step_thread)
        tracker = Tracker(bench_workcell, predictor, clock, bus.emit, learner=learner)
        _feed(tracker, clock, _samples(bench_workcell, reaches=12))
        learner.close()
        events[in_step_thread] = log
    assert events[True] == events[False]


# --------------------------------------------------------------------------- saving


def test_the_library_is_saved_on_the_worker_from_a_snapshot(bench_workcell, host, tmp_path: Path):
    path = tmp_path / "lib.npz"
    saves: list[tuple[str, int]] = []

    def save(snapshot: MotionLibrary) -> None:
        saves.append((threading.current_thread().name, len(snapshot)))
        snapshot.save(path)

    tracker, learner, predictor, clock, _ = _tracker(bench_workcell, host, in_step=True, save=save)
    _feed(tracker, clock, _samples(bench_workcell, reaches=8))
    learner.close()
    # saves run on the worker; only the last one, at close, may run on the closing thread
    assert any(name == "reachflow-learner" for name, _ in saves)
    assert all(name == "reachflow-learner" for name, _ in saves[:-1])
    assert learner.saved
    loaded = MotionLibrary.load(path, bench_workcell.areas, method="fused")
    assert {c.key for c in loaded} == {c.key for c in predictor.library}
    assert saves[-1][1] == len(predictor.library)


def test_a_snapshot_is_not_changed_by_later_installs(bench_workcell, host):
    predictor = make_predictor(host, _in_memory(bench_workcell), bench_workcell.areas)
    snapshot = predictor.library.snapshot()
    times = np.linspace(0.0, 1.0, 30)
    positions = np.column_stack([np.linspace(0.3, 0.8, 30), np.zeros(30), np.full(30, 0.8)])
    assert predictor.learn("N", "Q1", times, positions) is True
    assert len(predictor.library) == 1 and len(snapshot) == 0


def test_a_failing_save_is_a_warning_and_the_run_goes_on(bench_workcell, host):
    def save(snapshot: MotionLibrary) -> None:
        raise OSError("No space left on device")

    tracker, learner, predictor, clock, events = _tracker(
        bench_workcell, host, in_step=True, save=save
    )
    _feed(tracker, clock, _samples(bench_workcell, reaches=6))
    learner.close()
    warnings = [e["message"] for e in events if e["type"] == "warning"]
    assert warnings and all("could not save the motion library" in w for w in warnings)
    assert "No space left on device" in warnings[0]
    assert len(predictor.library) > 0 and not learner.saved


# --------------------------------------------------------------------------- errors


def test_a_failing_fit_is_a_warning_naming_the_motion(bench_workcell, host):
    tracker, learner, predictor, clock, events = _tracker(bench_workcell, host, in_step=True)
    plan = predictor.learning_job

    def broken(*args):
        job = plan(*args)

        def fit():
            raise ValueError("singular covariance")

        return LearningJob(job.origin, job.target, job.new_class, fit if job.fit else None)

    predictor.learning_job = broken
    _feed(tracker, clock, _samples(bench_workcell, reaches=6))
    learner.close()
    warnings = [e["message"] for e in events if e["type"] == "warning"]
    assert warnings
    assert "learning the motion" in warnings[0] and "singular covariance" in warnings[0]
    assert len(predictor.library) == 0
    assert any(e["type"] == "area" for e in events)  # the run went on


# --------------------------------------------------------------------------- shutdown


def test_close_waits_for_the_fit_in_flight_and_saves_it(bench_workcell, host, tmp_path: Path):
    path = tmp_path / "lib.npz"
    tracker, learner, predictor, clock, _ = _tracker(
        bench_workcell, host, in_step=False, save=lambda snapshot: snapshot.save(path)
    )
    held = HeldFits(predictor)
    _feed(tracker, clock, _samples(bench_workcell, reaches=3))
    assert held.started.wait(RELEASE_TIMEOUT_S) and len(predictor.library) == 0
    threading.Timer(0.05, held.release.set).start()
    learner.close()  # returns only once the held fit finished and was installed
    assert all(held.released_in_time) and len(predictor.library) > 0
    assert {c.key for c in MotionLibrary.load(path, bench_workcell.areas)} == {
        c.key for c in predictor.library
    }
    learner.close()  # idempotent


def test_ctrl_c_mid_fit_keeps_what_was_learnt(tmp_path: Path, host):
    workcell = load_workcell(write_bench_workcell(tmp_path), host)
    with RunGraph(workcell, host, RunOptions()) as graph:
        graph.build()
        graph.learner.in_step = False  # as live: the sample path goes on past the held fit
        held = HeldFits(graph.predictor)
        observe = graph.tracker.observe

        def observe_until_a_fit_is_held(sample):
            if held.started.is_set():
                threading.Timer(0.05, held.release.set).start()
                raise KeyboardInterrupt
            observe(sample)

        graph.tracker.observe = observe_until_a_fit_is_held
        summary = graph.run()
        worker = graph.learner._worker
    assert summary["interrupted"] is True and summary["ended_by"] == "interrupted"
    assert all(held.released_in_time) and summary["library_classes"] >= 1
    saved = MotionLibrary.load(tmp_path / "motions.npz", workcell.areas)
    assert len(saved) == summary["library_classes"]
    assert worker is None  # joined
