"""Running a workcell: the entry point ``reachflow run``, ``eval`` and ``record`` use.

Everything a run is made of, and the order it happens in, lives in
:mod:`reachflow.graph`; this module only turns the graph's sensing errors into one
:class:`RunError` line for the user.
"""

from __future__ import annotations

from reachflow.components import Event
from reachflow.evaluation import Judge
from reachflow.graph import RunError, RunGraph, RunOptions
from reachflow.host import PluginHost
from reachflow.prediction import Predictor
from reachflow.sensing import SensingError
from reachflow.workcell.model import Workcell

__all__ = ["Run", "RunError", "RunOptions", "run_workcell"]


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
            with RunGraph(self.workcell, self.host, self.options) as graph:
                graph.build()
                self.predictor, self.judge = graph.predictor, graph.judge
                self.summary = graph.run()
                return self.summary
        except SensingError as exc:
            raise RunError(str(exc)) from exc


def run_workcell(workcell: Workcell, host: PluginHost, options: RunOptions | None = None) -> Event:
    return Run(workcell, host, options).execute()
