"""The ``timeline-plot`` options, declared once.

:class:`PlotSettings` gives the schema (types, ranges, a ``.png`` path, unknown keys,
checked with file and line at ``reachflow validate``) and the check across options (a
window that ends before it starts); :func:`page_path` names the pages.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from reachflow.api import Settings, option


class PlotSettings(Settings):
    """The options of one ``timeline-plot`` output."""

    path: str = option(
        min_length=1,
        pattern=r"\.[pP][nN][gG]$",
        description="A .png file to write at the end of the run, relative to the workcell "
        "file's folder; missing folders are created and an existing file is replaced. "
        "Extra pages are written beside it as NAME-2.png, NAME-3.png ...",
    )
    width_s: float | None = option(
        None,
        exclusive_minimum=0,
        description="Split the run into stacked panels of this many seconds each (default: "
        "the whole run in one panel). Every panel spans a whole width_s, so a second is "
        "equally wide on all of them.",
        default_text="the whole run in one panel",
    )
    window: tuple[float, float] | None = option(
        None,
        description="[start_s, end_s]: plot only this part of the run (seconds on the run's "
        "clock; for a replay, the file's time); with width_s, this part is split into "
        "panels. start_s must be below end_s.",
        default_text="the whole run",
    )
    panels_per_page: int = option(
        6,
        minimum=1,
        maximum=12,
        description="Panels stacked in one PNG; more panels go to further pages.",
    )
    title: str | None = option(
        None,
        description="The plot's title (default: the workcell's name).",
        default_text="the workcell's `name`",
    )
    dpi: int = option(
        100,
        minimum=30,
        maximum=600,
        description="Resolution: pixels per inch of the 14-inch-wide figure (1400 pixels at "
        "100 dpi).",
    )

    def problems(self) -> Iterator[str]:
        if self.window is not None and not self.window[1] > self.window[0]:
            start, end = self.window
            low, high = min(start, end), max(start, end) if end != start else start + 10
            yield (
                f"window [{start:g}, {end:g}] ends before it starts; give [start_s, end_s] "
                f"with start_s < end_s, e.g. [{low}, {high}]"
            )


def page_path(first: Path, page: int) -> Path:
    """Page 1 is ``first``; page k is ``NAME-k.png`` beside it."""
    if page == 1:
        return first
    return first.with_name(f"{first.stem}-{page}{first.suffix}")
