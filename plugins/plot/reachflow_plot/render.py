"""Drawing a :class:`~reachflow_plot.timeline.Timeline` as PNG pages with matplotlib.

The picture is the one the thesis read its tests from, made readable at a glance: per
panel three tracks on one time axis,

1. **hand in**: one row per key-area, a band while the hand is inside it;
2. **predicted**: the same rows, a band from each prediction naming the area until the
   prediction changes (it is withdrawn when the hand enters an area);
3. **robot**: its state (moving, stopping, paused, waiting, idle, lost) as coloured
   bands, and below them the joint state it is heading into, coloured like the key-area
   that joint state reaches into (grey when it reaches into none), and labelled.

An area has one colour on every track, critical areas' rows are shaded, contacts are
red crosses with a red line through all tracks, and each demonstration (the reach that
taught a motion class, which is not judged) is a ring on the hand track.

The layout is fixed in inches, not fitted to the text, so the PNG's pixel size follows
from the number of areas and panels and the dpi alone (:func:`figure_pixels`).
matplotlib is imported only when drawing, through ``Figure`` and the Agg canvas
directly: no display is needed, and the process-wide pyplot backend (which another
output, a live view, may be using) is left alone.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from reachflow_plot.options import PlotSettings
from reachflow_plot.timeline import (
    HAND_LOST,
    PERCEPTION_PAUSED,
    ROBOT_STATES,
    Band,
    Timeline,
    by_label,
    clip,
    panel_windows,
    robot_bands,
    step_bands,
    summary_line,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from reachflow.api import Workcell

# --------------------------------------------------------------------------- layout
# Every length in inches. A panel, from the top: hand track, gap, prediction track,
# gap, robot track (2 rows), room for the time axis; panels are PANEL_GAP_IN apart.

FIGURE_WIDTH_IN = 14.0
LEFT_IN = 1.55
RIGHT_IN = 0.25
ROW_IN = 0.26
"""Height of one row: one area on the hand and prediction tracks, one robot row."""
MIN_AREA_ROWS = 2
"""The hand and prediction tracks are never shorter than this many rows (labels fit)."""
ROBOT_ROWS = 2
TRACK_GAP_IN = 0.1
AXIS_IN = 0.45
PANEL_GAP_IN = 0.2
TITLE_IN = 0.4
SUMMARY_IN = 0.3
LEGEND_ROW_IN = 0.25
SPEED_LINE_COLOUR = "#424242"
AREA_LEGEND_COLUMNS = 9
"""The legend's first rows: the areas and the critical-row shading, this many a row; its
last row: the robot states, contact, demonstration."""
HEADER_PAD_IN = 0.15
BOTTOM_IN = 0.1

MAX_TITLE_CHARS = 120
"""A longer title is cut where drawn: it would not fit the page, and laying out a huge
one stalls matplotlib for minutes (a 900 000-character ``name:``)."""

MAX_PANELS = 500
"""More panels than this is a mistake (width_s: 0.1 for an hour), not a plot to draw."""

# --------------------------------------------------------------------------- colours

AREA_COLOURS = (
    "#1f77b4", "#9467bd", "#17becf", "#8c564b", "#e377c2", "#bcbd22",
    "#7f7f7f", "#393b79", "#637939", "#8c6d31", "#7b4173", "#3182bd",
)
"""One colour per area, in workcell order; no red and no green, which mean contact and
a moving robot."""
STATE_COLOURS = {
    "moving": "#43a047",
    "stopping": "#fb8c00",
    "paused": "#e53935",
    "waiting": "#fdd835",
    "idle": "#cfd8dc",
    "lost": "#212121",
    PERCEPTION_PAUSED: "#8e24aa",
}
"""A pause for lost hand data is purple, apart from the red of a pause for a prediction."""
HAND_LOST_COLOUR = "#e0e0e0"
HAND_LOST_HATCH_COLOUR = "#757575"
"""Lost-hand periods: a hatched grey band across the hand track, not an empty row."""
UNKNOWN_STATE_COLOUR = "#9e9e9e"
NO_AREA_TARGET_COLOUR = "#b0bec5"
CRITICAL_ROW_COLOUR = "#fde4e4"
CRITICAL_LABEL_COLOUR = "#b71c1c"
CONTACT_COLOUR = "#ff1744"
INCOMPLETE_COLOUR = "#c62828"
AFTER_END_COLOUR = "#eeeeee"
LABEL_CHAR_IN = 0.065
"""Width of one character of a band label (7 pt): a label is drawn only where it fits."""


@dataclass(frozen=True)
class PlotStyle:
    """What the plot needs from the workcell: area rows and what is critical."""

    areas: tuple[str, ...]
    """Rows of the hand and prediction tracks, top to bottom."""
    critical: frozenset[str] = frozenset()
    joint_areas: Mapping[str, str] | None = None
    """Joint state -> the key-area it reaches into (the workcell's critical map)."""

    @classmethod
    def from_workcell(cls, workcell: Workcell) -> PlotStyle:
        return cls(
            areas=tuple(workcell.areas),
            critical=frozenset(workcell.critical_areas),
            joint_areas={j: a for j, a in workcell.critical_map.items() if a is not None},
        )

    def with_areas_seen(self, timeline: Timeline) -> PlotStyle:
        """Add rows for areas the events name but the workcell does not (never hide data)."""
        names = list(self.areas)
        for _, area in (*timeline.areas, *timeline.predictions):
            if area is not None and area not in names:
                names.append(area)
        if len(names) == len(self.areas):
            return self
        return PlotStyle(tuple(names), self.critical, self.joint_areas)

    def colour(self, area: str) -> str:
        index = self.areas.index(area) if area in self.areas else len(self.areas)
        return AREA_COLOURS[index % len(AREA_COLOURS)]


def figure_size_in(area_rows: int, panels: int) -> tuple[float, float]:
    """(width, height) in inches of a page with ``panels`` panels and ``area_rows`` areas."""
    rows = max(area_rows, MIN_AREA_ROWS)
    panels_in = panels * panel_height_in(rows) + (panels - 1) * PANEL_GAP_IN
    height = header_height_in(area_rows) + panels_in + BOTTOM_IN
    return FIGURE_WIDTH_IN, height


def legend_rows(area_rows: int) -> int:
    # + critical, hand lost and (when the robot's speed changed) the speed scale
    return math.ceil((area_rows + 3) / AREA_LEGEND_COLUMNS) + 1


def header_height_in(area_rows: int) -> float:
    """Title, summary line and legend, above the first panel."""
    return TITLE_IN + SUMMARY_IN + legend_rows(area_rows) * LEGEND_ROW_IN + HEADER_PAD_IN


def panel_height_in(rows: int) -> float:
    return (2 * rows + ROBOT_ROWS) * ROW_IN + 2 * TRACK_GAP_IN + AXIS_IN


def figure_pixels(area_rows: int, panels: int, dpi: int) -> tuple[int, int]:
    """(width, height) in pixels of such a page at ``dpi``."""
    width, height = figure_size_in(area_rows, panels)
    return round(width * dpi), round(height * dpi)


# --------------------------------------------------------------------------- pages


def render_pages(
    timeline: Timeline, style: PlotStyle, options: PlotSettings, title: str
) -> list[bytes]:
    """The PNG pages of ``timeline`` under ``title``: panels of ``options.width_s``
    seconds (or one), ``options.panels_per_page`` to a page."""
    style = style.with_areas_seen(timeline)
    start, end = _span(timeline, options)
    track_end = timeline.end_t if timeline.end_t is not None else end  # bands stop with data
    tracks = _Tracks(
        hand=step_bands(timeline.areas, track_end),
        lost=step_bands(timeline.hand_lost, track_end),
        predicted=step_bands(timeline.predictions, track_end),
        robot=robot_bands(timeline.robot, track_end),
    )
    windows, note = long_run_windows(timeline, start, end, options.width_s)
    per_page = options.panels_per_page
    pages = [windows[i : i + per_page] for i in range(0, len(windows), per_page)]
    if note:  # a long run: an overview of all of it comes first
        pages.insert(0, [(start, end)])
    header = summary_line(timeline.summary, timeline.end_t)
    rendered = []
    for number, page_windows in enumerate(pages, start=1):
        page = f"page {number}/{len(pages)}" if len(pages) > 1 else ""
        if note:
            page = f"{'overview, ' if number == 1 else ''}{page}; {note}"
        figure = _page_figure(
            timeline, style, options, title, tracks, page_windows, header, page
        )
        rendered.append(_png(figure, options.dpi))
    return rendered


def long_run_windows(
    timeline: Timeline, start: float, end: float, width_s: float | None
) -> tuple[list[tuple[float, float]], str]:
    """The panels to draw, and a note when they are not simply every ``width_s``.

    Up to :data:`MAX_PANELS` panels are drawn as asked. Beyond that (a session with a
    100 000 s gap in 60 s panels would take 1667), panels in which nothing changes are
    left out, and if that is still too many the panels are widened until it is not; the
    note says which, and the pages get an overview page of the whole run first.
    """
    windows = panel_windows(start, end, width_s)
    if len(windows) <= MAX_PANELS or width_s is None:
        return windows, ""
    changes = sorted(_change_times(timeline))
    width = width_s
    while True:
        windows = panel_windows(start, end, width)
        busy = [w for w in windows if _changes_in(changes, *w)]
        if len(busy) <= MAX_PANELS:
            break
        width *= 2
    left_out = len(windows) - len(busy)
    parts = [f"panels of {width:g} s" + (f" (width_s {width_s:g} was too many)"
                                         if width != width_s else "")]
    if left_out:
        parts.append(f"{left_out} panels where nothing changed left out")
    return busy or windows[:1], ", ".join(parts)


def _change_times(timeline: Timeline) -> list[float]:
    return [
        *(t for t, _ in timeline.areas),
        *(t for t, _ in timeline.predictions),
        *(t for t, _, _ in timeline.robot),
        *(c.t for c in timeline.contacts),
    ]


def _changes_in(changes: Sequence[float], lo: float, hi: float) -> bool:
    import bisect

    index = bisect.bisect_left(changes, lo)
    return index < len(changes) and changes[index] < hi


@dataclass(frozen=True)
class _Tracks:
    hand: list[Band]
    lost: list[Band]
    predicted: list[Band]
    robot: tuple[list[Band], list[Band]]


def _span(timeline: Timeline, options: PlotSettings) -> tuple[float, float]:
    if options.window is not None:
        return options.window
    start = timeline.first_t if timeline.first_t is not None else 0.0
    end = timeline.end_t if timeline.end_t is not None else start
    return (start, end) if end > start else (start, start + 1.0)


def _page_figure(
    timeline: Timeline,
    style: PlotStyle,
    options: PlotSettings,
    title: str,
    tracks: _Tracks,
    windows: Sequence[tuple[float, float]],
    header: str,
    page: str,
) -> Figure:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n_areas = len(style.areas)
    width_px, height_px = figure_pixels(n_areas, len(windows), options.dpi)
    # A quarter pixel more than wanted, because Agg truncates the size to whole pixels.
    size = ((width_px + 0.25) / options.dpi, (height_px + 0.25) / options.dpi)
    figure = Figure(figsize=size, dpi=options.dpi)
    FigureCanvasAgg(figure)
    width_in, height_in = figure_size_in(n_areas, len(windows))
    incomplete = timeline.incomplete
    title_y = 1 - 0.08 / height_in
    figure.text(LEFT_IN / width_in, title_y, shorten(title, MAX_TITLE_CHARS), fontsize=14,
                weight="bold",
                va="top", ha="left")
    if page:
        figure.text(1 - RIGHT_IN / width_in, title_y, page, fontsize=10, va="top", ha="right")
    figure.text(LEFT_IN / width_in, 1 - (TITLE_IN + 0.04) / height_in, header, fontsize=10,
                va="top", ha="left", color=INCOMPLETE_COLOUR if incomplete else "#212121",
                weight="bold" if incomplete else "normal")
    _legend(figure, style, width_in, height_in, speeds=bool(timeline.speeds))

    top = header_height_in(n_areas)
    rows = max(n_areas, MIN_AREA_ROWS)
    for lo, hi in windows:
        _panel(figure, style, timeline, tracks, (lo, hi), top, rows, (width_in, height_in))
        top += panel_height_in(rows) + PANEL_GAP_IN
    return figure


def _panel(
    figure: Figure,
    style: PlotStyle,
    timeline: Timeline,
    tracks: _Tracks,
    window: tuple[float, float],
    top_in: float,
    rows: int,
    size_in: tuple[float, float],
) -> None:
    width_in, height_in = size_in
    lo, hi = window

    def axes_at(top: float, height: float, share: Axes | None = None) -> Axes:
        rect = (LEFT_IN / width_in, 1 - (top + height) / height_in,
                (width_in - LEFT_IN - RIGHT_IN) / width_in, height / height_in)
        return figure.add_axes(rect, sharex=share)

    hand = axes_at(top_in, rows * ROW_IN)
    top_in += rows * ROW_IN + TRACK_GAP_IN
    predicted = axes_at(top_in, rows * ROW_IN, hand)
    top_in += rows * ROW_IN + TRACK_GAP_IN
    robot = axes_at(top_in, ROBOT_ROWS * ROW_IN, hand)
    hand.set_xlim(lo, hi)

    _area_track(hand, style, clip(tracks.hand, lo, hi), rows, "hand in")
    lost = clip(tracks.lost, lo, hi)
    if lost:
        hand.broken_barh([(b.start, b.duration) for b in lost], (-0.5, rows),
                         facecolors=HAND_LOST_COLOUR, edgecolors=HAND_LOST_HATCH_COLOUR,
                         hatch="////", linewidth=0, zorder=1.5)
    _area_track(predicted, style, clip(tracks.predicted, lo, hi), rows, "predicted")
    seconds_per_inch = (hi - lo) / (width_in - LEFT_IN - RIGHT_IN)
    states, targets = tracks.robot
    _robot_track(robot, style, clip(states, lo, hi), clip(targets, lo, hi), seconds_per_inch)

    for demo in timeline.demonstrations:
        if lo <= demo.t <= hi and demo.target in style.areas:
            hand.plot([demo.t], [_row_y(style, demo.target, rows)], "o", ms=6, mfc="none",
                      mec="black", mew=1.2, zorder=4)
    if timeline.speeds:  # the speed scale as a step line across the robot's rows
        times = [lo, *(t for t, _ in timeline.speeds), hi]
        scales = [1.0, *(k for _, k in timeline.speeds)]
        scales.append(scales[-1])
        ys = [-0.5 + ROBOT_ROWS * k for k in scales]
        robot.step(times, ys, where="post", color=SPEED_LINE_COLOUR, lw=0.8, zorder=4,
                   label="speed scale")
    contacts = [c.t for c in timeline.contacts if lo <= c.t <= hi]
    for t in contacts:
        for axes in (hand, predicted, robot):
            axes.axvline(t, color=CONTACT_COLOUR, lw=1.0, alpha=0.7, zorder=3)
    if contacts:
        robot.plot(contacts, [1] * len(contacts), "X", ms=9, mfc=CONTACT_COLOUR, mec="black",
                   mew=0.8, zorder=5, ls="none")

    end_t = timeline.end_t
    if end_t is not None and lo < end_t < hi:  # past the end of the data: not "nothing"
        for axes in (hand, predicted, robot):
            axes.axvspan(end_t, hi, color=AFTER_END_COLOUR, lw=0, zorder=1)
        hand.text(end_t, rows - 0.5, " end of run", fontsize=7.5, va="top", ha="left",
                  color="#616161", zorder=4)

    for axes in (hand, predicted):
        axes.tick_params(axis="x", labelbottom=False)
    for axes in (hand, predicted, robot):
        axes.grid(axis="x", color="#bdbdbd", lw=0.5)
        axes.set_axisbelow(True)
        axes.tick_params(axis="y", length=0, labelsize=8.5)
        axes.tick_params(axis="x", labelsize=8.5)
    robot.set_xlabel("time (s)", fontsize=9, labelpad=2)


def _row_y(style: PlotStyle, area: str, rows: int) -> int:
    """Areas top to bottom in workcell order (y grows upwards)."""
    return rows - 1 - style.areas.index(area)


def _area_track(axes: Axes, style: PlotStyle, bands: list[Band], rows: int, name: str) -> None:
    axes.set_ylim(-0.5, rows - 0.5)
    ticks, labels = [], []
    for area in style.areas:
        y = _row_y(style, area, rows)
        ticks.append(y)
        labels.append(area)
        if area in style.critical:
            axes.axhspan(y - 0.5, y + 0.5, color=CRITICAL_ROW_COLOUR, zorder=0, lw=0)
    for area, area_bands in by_label(bands).items():
        colour = style.colour(area)
        axes.broken_barh([(b.start, b.duration) for b in area_bands],
                         (_row_y(style, area, rows) - 0.36, 0.72),
                         facecolors=colour, edgecolors=colour, linewidth=0.5, zorder=2)
    axes.set_yticks(ticks, labels)
    for label in axes.get_yticklabels():
        if label.get_text() in style.critical:
            label.set_color(CRITICAL_LABEL_COLOUR)
            label.set_fontweight("bold")
    axes.set_ylabel(name, fontsize=9, labelpad=6)


def _robot_track(
    axes: Axes,
    style: PlotStyle,
    states: list[Band],
    targets: list[Band],
    seconds_per_inch: float,
) -> None:
    axes.set_ylim(-0.5, ROBOT_ROWS - 0.5)
    for state, state_bands in by_label(states).items():
        colour = STATE_COLOURS.get(state, UNKNOWN_STATE_COLOUR)
        axes.broken_barh([(b.start, b.duration) for b in state_bands], (0.64, 0.72),
                         facecolors=colour, edgecolors=colour, linewidth=0.5, zorder=2)
    joint_areas = style.joint_areas or {}
    for band in targets:
        area = joint_areas.get(band.label)
        colour = style.colour(area) if area is not None else NO_AREA_TARGET_COLOUR
        axes.broken_barh([(band.start, band.duration)], (-0.36, 0.72), facecolors=colour,
                         edgecolors="white", linewidth=0.6, zorder=2)
        text = f"{band.label} → {area}" if area is not None else band.label
        if band.duration >= (len(text) + 1) * LABEL_CHAR_IN * seconds_per_inch:
            axes.text(band.start + band.duration / 2, 0, text, ha="center", va="center",
                      fontsize=7, color="white" if area is not None else "#212121",
                      clip_on=True, zorder=3)
    axes.set_yticks([1, 0], ["state", "heading to"])
    axes.set_ylabel("robot", fontsize=9, labelpad=6)


def _legend(
    figure: Figure, style: PlotStyle, width_in: float, height_in: float, *, speeds: bool
) -> None:
    """Two legends: the areas (with the critical shading, the lost hand and, when the
    robot's speed changed, its scale line), then the robot's states and marks."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    areas: list[Any] = [Patch(color=style.colour(a), label=a) for a in style.areas]
    areas.append(Patch(color=CRITICAL_ROW_COLOUR, label="critical area (shaded row)"))
    robot: list[Any] = [Patch(color=STATE_COLOURS[s], label=f"robot {s}") for s in ROBOT_STATES]
    robot.insert(3, Patch(color=STATE_COLOURS[PERCEPTION_PAUSED],
                          label=f"robot {PERCEPTION_PAUSED}"))
    areas.append(Patch(facecolor=HAND_LOST_COLOUR, edgecolor=HAND_LOST_HATCH_COLOUR,
                       hatch="////", linewidth=0, label=HAND_LOST))
    if speeds:
        areas.append(Line2D([], [], color=SPEED_LINE_COLOUR, lw=0.8,
                            label="robot speed (line: 0 at the bottom, full at the top)"))
    robot.append(Line2D([], [], marker="X", ls="none", ms=9, mfc=CONTACT_COLOUR, mec="black",
                        mew=0.8, label="contact"))
    robot.append(Line2D([], [], marker="o", ls="none", ms=6, mfc="none", mec="black",
                        mew=1.2, label="demonstration (not judged)"))
    area_rows = legend_rows(len(style.areas)) - 1
    x = LEFT_IN / width_in
    for handles, row, columns in ((areas, 0, AREA_LEGEND_COLUMNS), (robot, area_rows, 9)):
        y = 1 - (TITLE_IN + SUMMARY_IN + row * LEGEND_ROW_IN) / height_in
        figure.legend(
            handles=handles, loc="upper left", bbox_to_anchor=(x, y), ncol=columns,
            frameon=False, fontsize=8.5, borderaxespad=0, borderpad=0, handlelength=1.6,
            columnspacing=1.4, labelspacing=0.35,
        )


def shorten(text: str, limit: int) -> str:
    """``text`` cut to ``limit`` characters, ending in an ellipsis when cut."""
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _png(figure: Figure, dpi: int) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, metadata={"Software": "reachflow-plot"})
    return buffer.getvalue()
