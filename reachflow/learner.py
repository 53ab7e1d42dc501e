"""Learning beside the sample path: fits and library saves on a worker thread.

Why: a mixture fit takes tens to hundreds of milliseconds and a library save touches
the disk, and both happened when the hand entered an area, in the sample path; live,
that stalled perception and the robot's supervision for as long. Now the predictor only
plans a completed motion there (:meth:`Predictor.learning_job`, cheap) and the fit runs
on one worker thread (scikit-learn and numpy release the GIL in much of it), in the
order the motions completed.

The library changes only on the sample thread, at one defined point: :meth:`Learner.sync`,
which the tracker calls when a reach begins, before the predictor reads the library for
it. Fitted classes are installed there, then the library's snapshot is handed back to
the worker to be saved (atomically, :meth:`MotionLibrary.save`).

- ``in_step`` (a replay, on the simulated clock): ``sync`` first waits for every planned
  fit of the classes the reach reads (``Predictor.library_scope``: for the fused method
  the classes from the reach's origin, for the thesis all). A reach therefore always
  sees every motion completed before it that it can use, exactly as when learning ran
  inline, and a replay gives the same events every time and the same events as before
  the worker existed. Waiting at the start of the next reach that reads the class,
  rather than at the motion's end, lets the fit overlap the hand's stay in the area
  and the reaches in between.
- live (a wall clock): ``sync`` installs what is finished and never waits; a class
  still being fitted joins at the next reach's start after it is done.

With ``process=True`` (``RunOptions.learner_process``) the worker thread hands each fit to a child
process (:mod:`reachflow.fit_worker`) and waits for it there, so the fit's Python never
holds the sample thread's GIL; a fit that cannot go to another process (it does not
pickle) runs on the thread, as does every fit after the child died, which is reported
once as a ``warning`` event. Saves go to the child too when the saver pickles (the run's
does), since building the ``.npz`` is Python that would hold the GIL as long.

A fit or save that fails is reported as a ``warning`` event (and logged) at the next
``sync`` or at :meth:`close`, never swallowed. :meth:`close` (the end of a run, also after
Ctrl-C) waits for the fits in flight, installs them, saves what was learnt and ends the
child process.
"""

from __future__ import annotations

import functools
import logging
import queue
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from reachflow.fit_worker import FitProcess, FitWorkerDied, NotPortable

if TYPE_CHECKING:
    from reachflow.components import EmitFn
    from reachflow.prediction import Predictor
    from reachflow.prediction.base import LearningJob
    from reachflow.prediction.library import MotionClass, MotionLibrary

log = logging.getLogger(__name__)

SaveFn = Callable[["MotionLibrary"], None]
"""Writes a library snapshot to the workcell's library file (on the worker thread)."""


@dataclass(eq=False)
class _Fit:
    job: LearningJob
    result: MotionClass | None = None
    error: BaseException | None = None
    notice: str | None = None
    """A warning about how the fit ran (the fit process died), for the sample thread."""


@dataclass(eq=False)
class _Save:
    snapshot: MotionLibrary
    error: BaseException | None = None


_Task = _Fit | _Save


class Learner:
    """Runs a predictor's learning jobs beside the sample path (see the module doc).

    Every method except the worker's loop is called from the sample thread.
    """

    def __init__(
        self,
        predictor: Predictor,
        emit: EmitFn,
        *,
        in_step: bool,
        save: SaveFn | None = None,
        thread: bool = True,
        process: bool = False,
    ) -> None:
        """``thread=False`` fits inside :meth:`submit` (a tracker built without a run, in
        tests and scripts: the same jobs, no thread to close). ``process=True`` (with the
        thread) runs the fits in a child process, started with the first fit."""
        self._predictor = predictor
        self._emit = emit
        self.in_step = in_step
        self._save = save
        self._use_thread = thread
        self._use_process = thread and process
        self._asked_for_process = self._use_process
        self._process: FitProcess | None = None
        """The fit process, once a fit needed it; None again after it died."""
        self._notice: str | None = None
        """A warning from the worker thread not handed to the sample thread yet."""
        self._process_fits = 0
        self.fit_seconds: list[float] = []
        """How long each fit took where it ran (the child or the thread)."""
        self._todo: queue.SimpleQueue[_Task | None] = queue.SimpleQueue()
        self._done: queue.SimpleQueue[_Task] = queue.SimpleQueue()
        self._outstanding = 0
        """Tasks handed to the worker whose outcome ``sync`` has not taken yet."""
        self._fits_outstanding = 0
        """Of those, the fits (a replay waits for them, not for saves) ..."""
        self._origins: Counter[str] = Counter()
        """... and how many of them by the origin of their class."""
        self._worker: threading.Thread | None = None
        self._closed = False
        self._draining = False
        self.fits = 0
        """Fits installed so far."""
        self.saved: bool = False
        """True once a save succeeded (the run lists the library among its files)."""

    # ------------------------------------------------------------------ sample thread

    def submit(self, job: LearningJob) -> None:
        """A planned motion; its fit (if any) runs on the worker."""
        if job.fit is None:  # learnt at once (a method without a split), or nothing to do
            self._after_change()
            return
        task = _Fit(job)
        if not self._use_thread:
            self._run(task)
            self._take(task)
            return
        self._hand_over(task)

    def sync(self, origin: str | None = None) -> None:
        """The defined point where fitted classes join the library: a reach from
        ``origin`` begins.

        In step, first wait for every planned fit of the classes the reach reads
        (``Predictor.library_scope``: the origin's, or all), so it sees them all.
        """
        if self.in_step:
            self._wait_for_fits(self._predictor.library_scope(origin))
        while True:
            try:
                task = self._done.get_nowait()
            except queue.Empty:
                return
            self._outstanding -= 1
            self._take(task)

    def close(self) -> None:
        """Wait for the fits in flight, install them, save the library, stop the worker.

        Idempotent; called when a run finishes (also after an error or Ctrl-C) so that
        nothing learnt is lost.
        """
        if self._closed:
            return
        self._closed = True  # from here saves run here, once the fits are all in
        self._draining = True
        while self._outstanding:
            task = self._done.get()
            self._outstanding -= 1
            self._take(task)
        self._draining = False
        self._after_change()  # one save of everything the fits in flight added
        if self._worker is not None:
            self._todo.put(None)
            self._worker.join()
            self._worker = None
        if self._process is not None:
            self._process.close()
            self._process = None
        if self._notice is not None:
            self._warn(self._notice)
            self._notice = None

    # ------------------------------------------------------------------ internals

    def _wait_for_fits(self, scope: str | None) -> None:
        """Take finished tasks, blocking, until no fit of classes from ``scope`` (None:
        any class) is outstanding; saves and other fits may stay."""
        while self._fits_outstanding if scope is None else self._origins[scope]:
            task = self._done.get()
            self._outstanding -= 1
            self._take(task)

    def _hand_over(self, task: _Task) -> None:
        if self._worker is None:
            self._worker = threading.Thread(
                target=self._work, name="reachflow-learner", daemon=True
            )
            self._worker.start()
        if isinstance(task, _Fit):
            self._fits_outstanding += 1
            self._origins[task.job.origin] += 1
        self._outstanding += 1
        self._todo.put(task)

    def _take(self, task: _Task) -> None:
        """A finished task's outcome, on the sample thread: install, warn, save."""
        if isinstance(task, _Save):
            if task.error is not None:
                self._warn(f"could not save the motion library: {_describe(task.error)}")
            else:
                self.saved = True
            return
        job = task.job
        if task.notice is not None:
            self._warn(task.notice)
        if self._use_thread:
            self._fits_outstanding -= 1
            self._origins[job.origin] -= 1
        if task.error is not None:
            self._warn(
                f"learning the motion {job.origin} -> {job.target} failed "
                f"({_describe(task.error)}); the library keeps what it had for it"
            )
            return
        assert task.result is not None
        self._predictor.library.put(task.result)
        self.fits += 1
        self._after_change()

    def _after_change(self) -> None:
        """The library changed (or a method that learns at once may have changed it):
        hand a snapshot to the worker to save."""
        library = self._predictor.library
        if self._save is None or self._draining or not library.dirty:
            return
        snapshot = library.snapshot()
        library.dirty = False
        task = _Save(snapshot)
        if self._use_thread and not self._closed:
            self._hand_over(task)
        else:
            self._run(task)
            self._take(task)

    def _warn(self, message: str) -> None:
        log.warning("%s", message)
        self._emit("warning", message=message)

    # ------------------------------------------------------------------ worker thread

    def _work(self) -> None:
        while (task := self._todo.get()) is not None:
            self._run(task)
            self._done.put(task)
            if isinstance(task, _Fit) and self._use_process and self._process is None:
                self._start_process()

    def _run(self, task: _Task) -> None:
        """Do one task; its error is kept for the sample thread to report."""
        try:
            if isinstance(task, _Fit):
                try:
                    fit = task.job.fit
                    assert fit is not None
                    task.result = self._call(fit, fitting=True)
                finally:
                    task.notice, self._notice = self._notice, None
            else:
                assert self._save is not None
                self._call(functools.partial(self._save, task.snapshot), fitting=False)
        except Exception as exc:  # reported by _take, on the sample thread
            task.error = exc

    def _call(self, work: Callable[[], Any], *, fitting: bool) -> Any:
        """``work()`` in the child process once it is ready and when ``work`` can go
        there (a save too: writing the library is Python that would hold the GIL), else
        here (on the worker thread, which alone owns the child)."""
        ready = False
        if self._process is not None:
            try:
                ready = self._process.ready()
            except FitWorkerDied as exc:
                self._process_died(exc)
        if ready and self._process is not None:
            try:
                result = self._process.call(work)
            except NotPortable:
                pass
            except FitWorkerDied as exc:
                self._process_died(exc)
            else:
                if fitting:
                    self.fit_seconds.append(self._process.seconds[-1])
                    self._process_fits += 1
                return result
        start = time.perf_counter()
        try:
            return work()
        finally:
            if fitting:
                self.fit_seconds.append(time.perf_counter() - start)

    def _start_process(self) -> None:
        """Start the child after the first fit (run here, so that the sample path never
        waits for the child's start); fits run here until it is ready."""
        try:
            self._process = FitProcess()
        except OSError as exc:
            self._use_process = False
            self._warn_later(f"could not start the learning process ({exc}); fitting here")

    def _warn_later(self, message: str) -> None:
        """A warning from the worker thread: it goes out with the next fit's outcome on
        the sample thread, or at :meth:`close`."""
        self._notice = message

    def _process_died(self, error: FitWorkerDied) -> None:
        """The child is gone: warn (on the sample thread, with this fit) and fit here
        from now on."""
        assert self._process is not None
        self._use_process = False
        self._process.close()
        self._process = None
        self._warn_later(f"{error}; learning goes on in the run's own process")

    def warm_up(self) -> None:
        """Start the fit process now and wait until it is ready, so that every fit runs
        there (a benchmark or a test; a run starts it after its first fit, which runs on
        the thread, and never waits for it). Call before the first job."""
        if self._use_process and self._process is None and self._worker is None:
            self._start_process()
            if self._process is not None and not self._process.wait_ready():
                self._process_died(FitWorkerDied("the learning process did not start"))

    def figures(self) -> dict[str, int]:
        """For the run's summary: with a child process, the fits that ran in it (fewer
        than the fits when it died and the thread took over)."""
        return {"fits_in_child": self._process_fits} if self._asked_for_process else {}

    @property
    def process_fits(self) -> int:
        """Fits that ran in the child process so far."""
        return self._process_fits

    @property
    def process_id(self) -> int | None:
        """The fit process's id while it runs (tests check it ends with the run)."""
        return self._process.pid if self._process is not None else None


def _describe(error: BaseException) -> str:
    return f"{type(error).__name__}: {error}"
