"""Running a workcell: the entry point ``reachflow run``, ``eval`` and ``record`` use.

Everything a run is made of, and the order it happens in, lives in
:mod:`reachflow.graph`; this module only turns the graph's sensing errors into one
:class:`RunError` line for the user.
"""

from __future__ import annotations

from pathlib import Path

from reachflow.components import ComponentError, Event
from reachflow.evaluation import Judge
from reachflow.graph import RunError, RunGraph, RunOptions
from reachflow.host import PluginHost
from reachflow.prediction import Predictor
from reachflow.sensing import SensingError
from reachflow.workcell.model import Workcell

__all__ = ["OutputFailed", "Run", "RunError", "RunOptions", "run_workcell"]


class OutputFailed(RunError):
    """The run completed (it has its summary) but an output failed while finishing (a plot
    that could not be written): the CLI still prints the summary, then this line."""

    def __init__(self, message: str, summary: Event, files: list[Path]) -> None:
        super().__init__(message)
        self.summary = summary
        self.files = files


class Run:
    """One execution of a workcell."""

    def __init__(self, workcell: Workcell, host: PluginHost, options: RunOptions | None = None):
        self.workcell = workcell
        self.host = host
        self.options = options or RunOptions()
        self.summary: Event | None = None
        self.predictor: Predictor | None = None
        self.judge: Judge | None = None
        self.files: list[Path] = []
        """What the run wrote for the user (library, event logs, plots), once it ended."""

    def execute(self) -> Event:
        """Run to the end of the data (or Ctrl-C) and return the ``summary`` event.

        :raises OutputFailed: the run ended, but closing an output failed.
        """
        graph = RunGraph(self.workcell, self.host, self.options)
        try:
            with graph:
                graph.build()
                self.predictor, self.judge = graph.predictor, graph.judge
                self.summary = graph.run()
        except SensingError as exc:
            raise RunError(str(exc)) from exc
        except ComponentError as exc:
            if self.summary is None:
                raise
            self.files = graph.files_written()
            raise OutputFailed(str(exc), self.summary, self.files) from exc
        self.files = graph.files_written()
        return self.summary


def run_workcell(workcell: Workcell, host: PluginHost, options: RunOptions | None = None) -> Event:
    return Run(workcell, host, options).execute()
