"""The ``timeline-plot`` output: a PNG timeline of the run, drawn when the run ends.

During the run it only keeps the area, prediction, robot, contact, speed and motion events, in
a compact :class:`~reachflow_plot.timeline.Timeline` (hand samples are counted, not
kept), so it costs almost nothing per event. When the run is over (``close()``, after
``reachflow_run_end``) it draws the pages and writes each with
:func:`reachflow.files.atomic_write`: a PNG is complete or absent, never half-written,
and a previous plot stays intact until a new one is whole.

Why ``close()`` and not ``reachflow_run_end``: pluggy stops calling a hook's other
implementations when one raises, so a plot that cannot be written would keep the other
outputs (a CAN bus's final frames) from hearing that the run ended. The host closes
outputs last, after everything else, and goes on closing when one of them raises.

A run that stops by an error gets a summary with ``ended_by: error`` (or none, if the
event stream itself broke); the plot then shows what was collected, marked INCOMPLETE
in red in its header with the error, because the plot of a run that went wrong is
the one a user most needs. A failure to draw it is logged, not raised, so it never hides
the error that stopped the run. A run that never produced an event (it failed while
opening its components) leaves any previous plot alone.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from reachflow import hookimpl
from reachflow.api import ComponentContext, ComponentError, Event, Output, atomic_write
from reachflow_plot.options import PlotSettings, page_path
from reachflow_plot.timeline import Timeline

_log = logging.getLogger(__name__)


class TimelinePlot(Output):
    """Draws the hand's areas, the predictions and the robot's state over time, as PNG."""

    type_name = "timeline-plot"
    description = (
        "A PNG of the run: the hand's area, the prediction and the robot's state on one "
        "time axis, drawn at the end of the run."
    )
    Settings = PlotSettings
    settings: PlotSettings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.path: Path = context.resolve(self.settings.path)
        """The first page's PNG."""
        self.title = self.settings.title or context.workcell.name
        self._opened = False
        self.timeline = Timeline()
        self.pages_written: list[Path] = []
        """The PNG files the last drawing wrote, page 1 first."""
        self._drawn = False

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        path = self.path
        if path.is_dir():
            raise ComponentError(f"timeline plot path {path} is a folder; give a .png file name")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ComponentError(
                f"cannot create the folder {path.parent} for the timeline plot: "
                f"{exc.strerror or exc}"
            ) from None
        try:  # at the start, not after an hour of run: is matplotlib there?
            import matplotlib.backends.backend_agg  # noqa: F401
        except ImportError as exc:
            raise ComponentError(
                f"the timeline plot needs matplotlib ({exc}); install it with "
                "`pip install 'matplotlib>=3.8'`"
            ) from None
        self._opened = True

    def close(self) -> None:
        """Draw and write the plot, once (see the module docstring). Safe to call twice."""
        if self._drawn or not self._opened or self.timeline.events == 0:
            return
        if self.timeline.summary is not None:
            try:
                self.draw()
            except ComponentError as exc:
                raise ComponentError(f"{self.context.yaml_path}: {exc}") from None
            return
        try:  # the run stopped by an error: that error matters more than the plot
            self.draw()
        except Exception as exc:
            _log.warning("timeline plot %s not written: %s", self.path, exc)

    def files_written(self) -> list[Path]:
        return list(self.pages_written)

    # ------------------------------------------------------------------ hooks

    @hookimpl
    def reachflow_event(self, event: Event) -> None:
        self.timeline.add(event)

    @hookimpl
    def reachflow_run_end(self, summary: Event) -> None:
        """The run ended normally; the drawing waits for ``close()``."""
        if self.timeline.summary is None:  # the summary normally arrived as an event
            self.timeline.add(summary)

    # ------------------------------------------------------------------ drawing

    def draw(self) -> list[Path]:
        """Draw the pages and write them; returns their paths. Draws once per run."""
        if not self._opened:
            raise ComponentError("the timeline plot was asked to draw before it was opened")
        self._drawn = True
        from reachflow_plot.render import PlotStyle, render_pages

        style = PlotStyle.from_workcell(self.context.workcell)
        pages = render_pages(self.timeline, style, self.settings, self.title)
        written = []
        try:
            for number, png in enumerate(pages, start=1):
                path = page_path(self.path, number)
                with atomic_write(path) as stream:
                    stream.write(png)
                written.append(path)
            _remove_stale_pages(self.path, len(pages))
        except OSError as exc:
            raise ComponentError(
                f"cannot write the timeline plot {page_path(self.path, len(written) + 1)}: "
                f"{exc.strerror or exc}"
            ) from None
        self.pages_written = written
        return written


def _remove_stale_pages(first: Path, pages: int) -> None:
    """Pages beyond this run's last, left by an earlier, longer run, would mislead."""
    number = pages + 1
    while (stale := page_path(first, number)).is_file():
        stale.unlink()
        number += 1
