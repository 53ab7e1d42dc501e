"""The ``timeline-plot`` options: their JSON Schema, and their meaning once checked.

The schema catches what a schema can (types, ranges, a ``.png`` path, unknown keys) with
file and line at ``reachflow validate``; :func:`parse_options` checks the rest (a window
that ends before it starts) and fills the defaults.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reachflow.components import ComponentError
from reachflow.workcell.model import Workcell

DEFAULT_DPI = 100
DEFAULT_PANELS_PER_PAGE = 6

OPTIONS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "path": {
            "type": "string",
            "minLength": 1,
            "pattern": r"\.[pP][nN][gG]$",
            "description": (
                "A .png file to write at the end of the run, relative to the workcell file's "
                "folder; missing folders are created and an existing file is replaced. "
                "Extra pages are written beside it as NAME-2.png, NAME-3.png ..."
            ),
        },
        "width_s": {
            "type": "number",
            "exclusiveMinimum": 0,
            "description": (
                "Split the run into stacked panels of this many seconds each (default: "
                "the whole run in one panel)."
            ),
        },
        "window": {
            "type": "array",
            "items": {"type": "number"},
            "minItems": 2,
            "maxItems": 2,
            "description": (
                "[start_s, end_s]: plot only this part of the run (seconds on the run's "
                "clock); with width_s, this part is split into panels."
            ),
        },
        "panels_per_page": {
            "type": "integer",
            "minimum": 1,
            "maximum": 12,
            "default": DEFAULT_PANELS_PER_PAGE,
            "description": "Panels stacked in one PNG; more panels go to further pages.",
        },
        "title": {
            "type": "string",
            "description": "The plot's title (default: the workcell's name).",
        },
        "dpi": {
            "type": "integer",
            "minimum": 30,
            "maximum": 600,
            "default": DEFAULT_DPI,
            "description": "Resolution: pixels per inch of the 14-inch-wide figure.",
        },
    },
    "required": ["path"],
}


@dataclass(frozen=True)
class PlotOptions:
    """Checked ``timeline-plot`` options, defaults filled in."""

    path: Path
    """The first page's PNG (absolute, or relative to the working folder)."""
    title: str
    dpi: int = DEFAULT_DPI
    width_s: float | None = None
    window: tuple[float, float] | None = None
    panels_per_page: int = DEFAULT_PANELS_PER_PAGE

    def page_path(self, page: int) -> Path:
        """Page 1 is ``path``; page k is ``NAME-k.png`` beside it."""
        if page == 1:
            return self.path
        return self.path.with_name(f"{self.path.stem}-{page}{self.path.suffix}")


def parse_options(options: Mapping[str, Any], workcell: Workcell) -> PlotOptions:
    """Options the schema already checked, turned into :class:`PlotOptions`.

    :raises ComponentError: for what the schema cannot check, with the fix.
    """
    window = options.get("window")
    if window is not None:
        start, end = float(window[0]), float(window[1])
        if not end > start:
            raise ComponentError(
                f"window [{window[0]}, {window[1]}] ends before it starts; give "
                f"[start_s, end_s] with start_s < end_s, e.g. [{min(start, end)}, "
                f"{max(start, end) if end != start else start + 10}]"
            )
        window = (start, end)
    width = options.get("width_s")
    return PlotOptions(
        path=workcell.resolve(options["path"]),
        title=str(options.get("title", workcell.name)),
        dpi=int(options.get("dpi", DEFAULT_DPI)),
        width_s=float(width) if width is not None else None,
        window=window,
        panels_per_page=int(options.get("panels_per_page", DEFAULT_PANELS_PER_PAGE)),
    )
