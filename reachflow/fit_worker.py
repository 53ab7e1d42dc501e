"""Learning fits in a child process, so that they never hold the sample path's GIL.

Why: a fit is numpy EM and RTG's DTW, thousands of small array operations driven from
Python. On the learner's thread each of them holds the GIL between the numpy calls, and
the sample thread waits for it: with 30 classes a busy session's longest sample-path
stall was 20-34 ms, although a sample's own work is well under a millisecond. A child
process has its own interpreter: the fit runs on the other core and the sample thread
only pays for handing the job over (pickling a few kilobytes, on the learner's thread).

The child is ``python -m reachflow.fit_worker`` with its stdin and stdout as pipes; a
job and its answer are length-prefixed pickles. Pickle is used for this internal link
only, between two processes of the same run and the same installation: never for a file
a user gives or receives (the motion library is an ``.npz`` without pickle). A job is a
:attr:`LearningJob.fit <reachflow.prediction.base.LearningJob>` that pickles (a
``functools.partial`` of a module-level function over arrays and plain values); one that
does not (a closure) is :class:`NotPortable` and the learner runs it on its thread.

The child exits when its stdin closes (the run closed it, or the run's process died), so
it never outlives the run. If it dies (killed, out of memory) the read of its answer
ends early and :meth:`FitProcess.call` raises :class:`FitWorkerDied` at once; if it
hangs, it is killed after ``ANSWER_TIMEOUT_S`` and the same is raised. The learner then
warns and runs the remaining fits on its thread: a run never hangs on its child.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import time
from collections.abc import Callable
from typing import IO, Any

_HEADER = struct.Struct("<Q")
"""Each message: its length (8 bytes, little-endian), then its pickle."""
CLOSE_TIMEOUT_S = 5.0
"""How long :meth:`FitProcess.close` gives the child to exit before it is killed."""
ANSWER_TIMEOUT_S = 120.0
"""A job the child has not answered in this long is given up: the child is killed and
the job runs on the learner's thread (a fit takes milliseconds to a second; a child
that hangs must not hang a replay that waits for its fits)."""


class FitWorkerDied(RuntimeError):
    """The fit process ended without answering (killed, crashed, out of memory)."""


class NotPortable(TypeError):
    """The job cannot be sent to another process (it does not pickle)."""


class FitProcess:
    """One child process that runs fits one at a time (:meth:`call`).

    Used from one thread at a time (the learner's worker thread).
    """

    def __init__(self, answer_timeout_s: float = ANSWER_TIMEOUT_S) -> None:
        self._answer_timeout_s = answer_timeout_s
        env = dict(os.environ)
        # the child must import what the parent can: the fit's module, a plugin's
        env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
        self._process = subprocess.Popen(
            [sys.executable, "-m", "reachflow.fit_worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
            close_fds=True,
        )
        self.seconds: list[float] = []
        """Time each fit took inside the child (a benchmark reports it)."""
        self._ready = False

    def ready(self) -> bool:
        """True once the child has started and imported numpy and the prediction code
        (about 0.3 s); never blocks. Until then the learner fits on its thread."""
        if not self._ready:
            stdout = self._process.stdout
            assert stdout is not None
            if select.select([stdout], [], [], 0)[0]:
                self._take_hello()
        return self._ready

    def wait_ready(self) -> bool:
        """Block until the child is ready; False when it ended instead."""
        try:
            self._take_hello()
        except FitWorkerDied:
            return False
        return True

    def _take_hello(self) -> None:
        stdout = self._process.stdout
        assert stdout is not None
        if _read(stdout) is None:
            code = self._process.wait()
            raise FitWorkerDied(f"the learning process (pid {self.pid}) ended with code {code}")
        self._ready = True

    @property
    def pid(self) -> int:
        return self._process.pid

    def alive(self) -> bool:
        return self._process.poll() is None

    def call(self, fit: Callable[[], Any]) -> Any:
        """Run ``fit()`` in the child and return its result, or raise its error.

        Raises :class:`NotPortable` when ``fit`` does not pickle (nothing was sent), and
        :class:`FitWorkerDied` when the child ended before answering, or did not answer
        within the answer timeout (it is killed then).
        """
        try:
            message = pickle.dumps(fit, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # closures, locks, open files: not for another process
            raise NotPortable(f"the fit does not pickle ({exc})") from None
        if not self._ready:
            self._take_hello()
        stdin, stdout = self._process.stdin, self._process.stdout
        assert stdin is not None and stdout is not None
        try:
            _write(stdin, message)
            if not select.select([stdout], [], [], self._answer_timeout_s)[0]:
                self._process.kill()
                self._process.wait()
                raise FitWorkerDied(
                    f"the learning process (pid {self.pid}) did not answer in "
                    f"{self._answer_timeout_s:g} s and was stopped"
                )
            answer = _read(stdout)
        except (BrokenPipeError, OSError, EOFError):
            answer = None
        if answer is None:
            code = self._process.wait()
            raise FitWorkerDied(f"the learning process (pid {self.pid}) ended with code {code}")
        ok, value, seconds = pickle.loads(answer)
        self.seconds.append(seconds)
        if ok:
            return value
        raise value

    def close(self) -> None:
        """Let the child exit (its stdin closes); kill it if it does not. Idempotent."""
        process = self._process
        if process.stdin is not None and not process.stdin.closed:
            with contextlib.suppress(OSError):  # a dead child's pipe
                process.stdin.close()
        try:
            process.wait(CLOSE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        if process.stdout is not None:
            process.stdout.close()


def _write(stream: IO[bytes], message: bytes) -> None:
    stream.write(_HEADER.pack(len(message)))
    stream.write(message)
    stream.flush()


def _read(stream: IO[bytes]) -> bytes | None:
    """One message, or None at the end of the stream (the other side closed or died)."""
    header = _read_exactly(stream, _HEADER.size)
    if header is None:
        return None
    return _read_exactly(stream, _HEADER.unpack(header)[0])


def _read_exactly(stream: IO[bytes], size: int) -> bytes | None:
    chunks, left = [], size
    while left:
        chunk = stream.read(left)
        if not chunk:
            return None
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def serve(inbox: IO[bytes], outbox: IO[bytes]) -> None:
    """The child's loop: say hello once the prediction code is imported, then read a
    job, run it, answer ``(ok, result or error, seconds)``, until the parent closes the
    pipe."""
    import reachflow.prediction  # noqa: F401  (what most fits unpickle into)

    _write(outbox, b"ready")
    while (message := _read(inbox)) is not None:
        start = time.perf_counter()
        try:
            answer: tuple[bool, Any, float] = (True, pickle.loads(message)(), 0.0)
        except Exception as exc:
            answer = (False, exc, 0.0)
        answer = (answer[0], answer[1], time.perf_counter() - start)
        try:
            data = pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # a result or error that does not pickle: say which
            value = answer[1] if not answer[0] else exc
            error = RuntimeError(f"{type(value).__name__}: {value}")
            data = pickle.dumps((False, error, answer[2]), protocol=pickle.HIGHEST_PROTOCOL)
        _write(outbox, data)


CHILD_NICENESS = 10
"""The child yields the CPU to the sample path: on a busy 2-core machine a fit at the
same priority preempted the sample thread for 5-7 ms at a time; at this niceness the
scheduler gives the run's process about nine tenths of a contended core."""


if __name__ == "__main__":
    # Ctrl-C reaches the whole process group: the run handles it and closes this child
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(OSError):  # a platform without nice(): same priority
        os.nice(CHILD_NICENESS)
    # stdout carries the answers: anything a fit prints goes to stderr instead
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    serve(sys.stdin.buffer, answers)
