# reachflow_walkthrough/output.py
"""Output type ``walk-stops``: one CSV row per robot pause, written when the run ends.

An output is a subscriber: the run registers it as a plugin and calls its ``@hookimpl``
methods. It collects rows while the run goes (cheap, on the run's thread) and writes the
file once, atomically, so a reader never sees half of it.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from typing import Any

from reachflow import hookimpl
from reachflow.api import ComponentContext, Event, Output, Settings, atomic_write, option

HEADER = ("t", "target", "reason")


class WalkStops(Output):
    """Rows ``t, target, reason``: each time a ``robot`` event says the robot came to rest
    ``paused`` (a reason that changes while it stays paused is no new row)."""

    type_name = "walk-stops"
    description = "Writes one CSV row per robot pause: t, target, reason (example)."

    class Settings(Settings):
        path: str = option(
            min_length=1, description="CSV file to write, relative to the workcell's folder."
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.rows: list[tuple[float, str, str]] = []
        self._paused = False

    @hookimpl
    def reachflow_event(self, event: Event) -> None:
        """Every event of the run, in order, as a dict: keep this fast."""
        if event["type"] != "robot":
            return
        paused = event["state"] == "paused"
        if paused and not self._paused:
            self.rows.append((event["t"], event["target"] or "", event["reason"]))
        self._paused = paused

    @hookimpl
    def reachflow_run_end(self, summary: Event) -> None:
        """Once, after the summary, however the run ended: write what was collected."""
        with atomic_write(self.context.resolve(self.settings.path), text=True) as file:
            writer = csv.writer(file, lineterminator="\n")
            writer.writerow(HEADER)
            writer.writerows((repr(t), target, reason) for t, target, reason in self.rows)
