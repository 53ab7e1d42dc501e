"""Every hook reachflow calls, in one place. The docstrings are the documentation.

A plugin is a module (or object) with functions marked ``@reachflow.hookimpl`` whose
names match the specifications below; it is found through the ``reachflow`` entry-point
group. Hooks are grouped by phase: start-up, validation, run, events, shutdown.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from reachflow import hookspec

if TYPE_CHECKING:
    from reachflow.components import Component, Event
    from reachflow.workcell.errors import WorkcellProblem
    from reachflow.workcell.model import Workcell


# --------------------------------------------------------------------------- start-up


@hookspec
def reachflow_component_types() -> list[type[Component]]:
    """Register component types.

    Called once when the host loads plugins. Return a list of
    :class:`reachflow.components.Component` subclasses; each has a unique ``type_name``
    within its ``kind`` and declares its options as ``Settings`` (from which its
    ``options_schema``, a JSON Schema, is derived). A prediction method is a type of kind
    ``predictor`` (a :class:`reachflow.prediction.Predictor`). Keep the classes cheap to
    import: import heavy libraries in ``open()``.

    :return: component classes; results of all plugins are merged.
    """


@hookspec
def reachflow_add_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add subcommands to the ``reachflow`` command line.

    Called once while the CLI is built. Add a parser with
    ``subparsers.add_parser(name, help=...)`` and set ``func`` on it with
    ``set_defaults(func=callable)``; the callable receives the parsed namespace and
    returns the exit status.

    :param subparsers: the CLI's subparser collection.
    """


# --------------------------------------------------------------------------- validation


@hookspec
def reachflow_check_workcell(workcell: Workcell) -> list[WorkcellProblem]:
    """Check a workcell across components, after every other validation phase passed.

    Called once for every workcell file that is validated (``reachflow validate``, and
    every command that loads one, before anything opens), with the workcell built from
    it, only when the YAML, type, schema and reference checks found no error. A plugin
    checks what only it knows: how its component's options fit the rest of the workcell
    (a ``ur-rtde`` robot in a pendant mode with a task that issues motions). Read
    ``workcell`` only; open no device, file or socket. An exception here is reported as
    an error naming the plugin, and the other plugins' checks still run.

    :param workcell: the validated workcell; ``workcell.data`` is the file as written.
    :return: the problems found, empty when none: each a
        :class:`reachflow.workcell.WorkcellProblem` with the key path it is about,
        reported as ``FILE:LINE:COL: key.path: message``; an error stops the workcell
        from loading, a warning does not. Results of all plugins are merged.
    """


# --------------------------------------------------------------------------- run


@hookspec
def reachflow_run_start(workcell: Workcell, options: dict[str, Any]) -> None:
    """A run is about to start: every component is open and started.

    Called once per run, before the first sample. A plugin may prepare per-run state.

    :param workcell: the validated workcell.
    :param options: run options (``predict``: whether predictions may pause the robot).
    """


# --------------------------------------------------------------------------- events


@hookspec
def reachflow_event(event: Event) -> None:
    """An event was published on the run's event stream.

    Called for every event, in order, on the run's thread; keep it fast (buffer, do not
    block). ``event`` has at least ``t`` (run clock, seconds) and ``type``; its fields are
    described by ``schemas/events.schema.json``. Do not modify it. Outputs declared in
    the workcell are registered as plugins for the run and receive this hook. An
    exception here is reported with the plugin's name and ends the run with the robot
    paused: a subscriber the user relies on must not fail silently.

    :param event: the event, a JSON-compatible dict.
    """


# --------------------------------------------------------------------------- shutdown


@hookspec
def reachflow_run_end(summary: Event) -> None:
    """The run ended (data ended, Ctrl-C, or an error); ``summary`` is its last event.

    Called once per run after the ``summary`` event and before components are closed.

    :param summary: the ``summary`` event with the run's figures.
    """
