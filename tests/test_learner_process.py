"""Fits in a child process (reachflow/fit_worker.py): same events, failure, shutdown.

Behaviour, not timing: the child gives the thread's results; a killed child is reported
and learning goes on; no child outlives its learner or its run.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from reachflow.clock import SimulatedClock
from reachflow.events import EventBus
from reachflow.fit_worker import FitProcess, FitWorkerDied, NotPortable
from reachflow.graph import RunGraph, RunOptions
from reachflow.learner import Learner
from reachflow.prediction import MotionLibrary, make_predictor
from reachflow.samples import HandSample
from reachflow.simulate import simulate_for_workcell
from reachflow.testing import write_bench_workcell
from reachflow.tracker import Tracker
from reachflow.workcell import load_workcell


def _samples(workcell, reaches: int, seed: int = 5):
    session = simulate_for_workcell(workcell, reaches=reaches, seed=seed)
    for t, p in zip(session.times, session.positions, strict=True):
        position = None if np.isnan(p).any() else (float(p[0]), float(p[1]), float(p[2]))
        yield HandSample(float(t), position, 1.0 if position else 0.0)


def _replay(workcell, host, *, process: bool, reaches: int = 12, before=None):
    """Events of an in-step replay (from an empty library), and its learner, closed."""
    clock = SimulatedClock()
    events: list[dict] = []
    bus = EventBus(clock)
    bus.subscribe(lambda record: events.append(record.as_dict()))
    prediction = dataclasses.replace(workcell.prediction, library=None)
    predictor = make_predictor(host, prediction, workcell.areas)
    learner = Learner(predictor, bus.emit, in_step=True, process=process)
    learner.warm_up()
    if before is not None:
        before(learner)
    tracker = Tracker(workcell, predictor, clock, bus.emit, learner=learner)
    for sample in _samples(workcell, reaches):
        clock.advance_to(sample.t)
        tracker.observe(sample)
    learner.close()
    return events, learner


def _gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def test_fits_in_the_child_give_the_events_of_fits_on_the_thread(bench_workcell, host):
    in_child, learner = _replay(bench_workcell, host, process=True)
    on_thread, _ = _replay(bench_workcell, host, process=False)
    assert learner.process_fits == learner.fits > 0  # every fit ran in the child
    assert in_child == on_thread


def test_two_replays_with_the_fit_process_give_the_same_events(bench_workcell, host):
    first, _ = _replay(bench_workcell, host, process=True)
    second, _ = _replay(bench_workcell, host, process=True)
    assert first == second
    assert any(e["type"] == "motion" and e["learnt"] for e in first)


def test_a_killed_fit_process_is_reported_and_learning_goes_on(bench_workcell, host):
    pids: list[int] = []

    def kill(learner: Learner) -> None:
        assert learner.process_id is not None
        pids.append(learner.process_id)
        os.kill(learner.process_id, signal.SIGKILL)

    events, learner = _replay(bench_workcell, host, process=True, before=kill)
    warnings = [e["message"] for e in events if e["type"] == "warning"]
    assert len(warnings) == 1 and "learning process" in warnings[0]
    assert str(pids[0]) in warnings[0]
    assert learner.fits > 0 and learner.process_fits == 0  # fitted on the thread instead
    assert learner.process_id is None and _gone(pids[0])
    on_thread, _ = _replay(bench_workcell, host, process=False)
    assert [e for e in events if e["type"] != "warning"] == on_thread


def test_no_fit_process_is_left_after_a_run(tmp_path: Path, host):
    workcell = load_workcell(write_bench_workcell(tmp_path), host)
    with RunGraph(workcell, host, RunOptions(learner_process=True)) as graph:
        graph.build()
        assert graph.learner is not None
        graph.learner.warm_up()
        pid = graph.learner.process_id
        assert pid is not None and not _gone(pid)
        summary = graph.run()
    assert summary["library_classes"] > 0 and graph.learner.process_fits > 0
    assert graph.learner.process_id is None and _gone(pid)
    assert graph.learner.saved  # the library was written (by the child)
    saved = MotionLibrary.load(tmp_path / "motions.npz", workcell.areas)
    assert len(saved) == summary["library_classes"]


def test_a_fit_that_does_not_pickle_is_not_sent(tmp_path: Path):
    child = FitProcess()
    try:
        assert child.wait_ready()
        with pytest.raises(NotPortable):
            child.call(lambda: 1)
        assert child.call(functools.partial(sum, [1, 2, 3])) == 6  # the child still serves
        with pytest.raises(ZeroDivisionError):
            child.call(functools.partial(divmod, 1, 0))  # its error comes back as raised
    finally:
        child.close()
    assert _gone(child.pid)


def test_a_child_that_does_not_answer_is_stopped_not_waited_for():
    child = FitProcess(answer_timeout_s=0.5)
    assert child.wait_ready()
    with pytest.raises(FitWorkerDied, match="did not answer"):
        child.call(functools.partial(time.sleep, 30))
    child.close()
    assert _gone(child.pid)
