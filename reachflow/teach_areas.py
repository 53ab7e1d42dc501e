"""``reachflow teach areas WORKCELL``: set key-area centres by holding a hand over them.

Measuring a bench with a tape is slow and puts the areas where the tape says, not where
the sensor sees the hand. Here the operator holds a hand still over each spot; the hand
positions the run would see (pose model, localizer, sensor pose) are averaged once the
hand has settled, shown with their spread, and written as ``areas.NAME.center`` after
the operator confirms, changing nothing else in the file.

The file is changed only at the very end, once, atomically, and only when:

* the operator said yes (Ctrl-C, end of input or anything but "y" changes nothing);
* the edited text parses to exactly the old data with the new centres, and passes the
  same validation as ``reachflow validate`` (an edit can never leave a broken workcell);
* the file on disk is still the one read at the start (a concurrent edit is not lost).

Layout is kept by :mod:`reachflow.workcell.edit`, which replaces only the text of the
three numbers of each centre, so comments, blank lines, flow or block style, alignment
and line endings stay byte for byte. A centre written through an anchor (``*name`` or a
``<<:`` merge) is refused before anything is measured: changing it would change other
places.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import tempfile
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from reachflow.files import atomic_write
from reachflow.workcell.edit import YamlEditError, number_spans, replace_numbers
from reachflow.workcell.errors import did_you_mean

if TYPE_CHECKING:
    from reachflow.geometry import Area
    from reachflow.host import PluginHost
    from reachflow.samples import HandSample
    from reachflow.workcell.errors import Diagnostic
    from reachflow.workcell.model import Workcell
    from reachflow.workcell.validate import ValidationResult

Centre = tuple[float, float, float]

_BOM = "\ufeff"


class TeachAreasError(Exception):
    """Teaching cannot go on, or its result cannot be written; one line, file named.

    The workcell file is never changed when this is raised.
    """


@dataclass(frozen=True)
class TeachSettings:
    """How still is still, and when a measurement deserves a warning."""

    still_window_s: float = 0.5
    """The hand counts as still once its positions over this long spread less than
    ``still_spread_m``; averaging starts then."""
    still_spread_m: float = 0.015
    """Standard deviation, per axis, below which the hand is still. A held hand seen by
    a Kinect at 1-2 m jitters by a few millimetres to a centimetre (pose-model jitter of
    a few pixels); a reaching one moves centimetres in a frame."""
    min_still_samples: int = 5
    """Hand positions the stillness window needs, so a few lucky samples do not count."""
    max_wait_s: float = 30.0
    """Sensor seconds to wait for a still hand before giving up on this area."""
    min_samples: int = 10
    """Fewer hand positions than this in the hold gives a warning (mean less certain)."""
    warn_drift_m: float = 0.02
    """The means of the hold's first and second halves further apart than this give a
    warning: the hand crept away from the spot (a quarter of a typical 8 cm radius)."""
    warn_spread_m: float = 0.025
    """A spread (std, any axis) above this over the hold gives a warning: the positions
    are too noisy to trust the mean without a look."""
    no_data_s: float = 10.0
    """Wall-clock seconds with no sample at all (only idle ticks) before giving up."""
    wall_clock: Callable[[], float] = time.monotonic


@dataclass(frozen=True)
class Measurement:
    """A still hand's mean position over the hold, how much it spread, and from what."""

    centre: Centre
    std_m: Centre
    samples: int
    lost: int
    warnings: tuple[str, ...] = ()

    def describe(self) -> str:
        sx, sy, sz = (100.0 * v for v in self.std_m)
        return (
            f"[{', '.join(format_metres(v) for v in self.centre)}] m, spread (std) "
            f"x {sx:.1f}, y {sy:.1f}, z {sz:.1f} cm, {self.samples} samples"
            + (f" ({self.lost} lost)" if self.lost else "")
        )


class NotMeasured(Exception):
    """This area could not be measured this time (the operator may try again)."""


class _StopTeaching(Exception):
    """The operator asked to teach no further areas (those taught can still be written)."""


def format_metres(value: float) -> str:
    """Millimetre precision, the most a hand position can claim: ``0.300``, never ``-0.000``."""
    text = f"{round(float(value), 3):.3f}"
    return "0.000" if text == "-0.000" else text


# ---------------------------------------------------------------------- the command


def teach_areas(
    workcell_path: Path,
    samples: Iterator[HandSample | None],
    *,
    areas: list[str] | None = None,
    hold_s: float = 2.0,
    ask: Callable[[str], str] = input,
    say: Callable[[str], None] = print,
    host: PluginHost | None = None,
    settings: TeachSettings | None = None,
) -> dict[str, Centre]:
    """Teach the centres of ``areas`` (default: every area, in file order) and write them.

    ``samples`` are the hand positions the run would see; a live source should yield
    the latest frame's, not a backlog from while the operator read a prompt. ``None``
    items (idle ticks of a live source) are skipped but let a dead sensor time out.
    ``hold_s`` is how long, in sensor time, positions are averaged once the hand is
    still. Returns the centres written (rounded as in the file); empty when nothing was
    written. Raises
    :class:`~reachflow.workcell.WorkcellInvalid` when the workcell is invalid to begin
    with and :class:`TeachAreasError` when teaching cannot go on; in both cases, and on
    Ctrl-C, the file is not changed.
    """
    from reachflow.host import load_host

    if not hold_s > 0.0:
        raise TeachAreasError(f"the hold time must be positive, not {hold_s} s")
    settings = settings or TeachSettings()
    path = Path(workcell_path)
    file = str(workcell_path)
    host = host or load_host()
    original = _read_bytes(path, file)
    bom, text = _decode(original, file)
    workcell = _valid_workcell(path, host)
    names = _chosen_areas(list(workcell.areas), areas, file)
    _check_editable(text, file, names)

    known = dict(workcell.areas)
    taught: dict[str, Measurement] = {}
    try:
        for index, name in enumerate(names, 1):
            area = known[name]
            say(f"[{index}/{len(names)}] area {name}: centre in the file "
                f"[{', '.join(format_metres(v) for v in area.center)}]")
            try:
                measurement = _teach_one(name, known, samples, hold_s, ask, say, settings)
            except _StopTeaching:
                break
            if measurement is None:
                continue
            taught[name] = measurement
            known[name] = dataclasses.replace(area, center=_rounded(measurement.centre))
        if not taught:
            say(f"nothing taught; {file} not changed")
            return {}
        centres = {name: _rounded(m.centre) for name, m in taught.items()}
        say("to write:")
        for name, m in taught.items():
            say(f"  areas.{name}.center: {m.describe()}")
        answer = _answer(ask, f"Write {len(centres)} area centre(s) to {file}? [y/N] ")
        if (answer or "").strip().lower() not in ("y", "yes"):
            say(f"not written; {file} not changed")
            return {}
    except KeyboardInterrupt:
        say(f"\ninterrupted; {file} not changed")
        raise

    edited = _edited_text(text, file, centres)
    changes = {("areas", name, "center"): centre for name, centre in centres.items()}
    _check_edit(path, file, bom + edited, text, changes, host, say)
    if _read_bytes(path, file) != original:
        raise TeachAreasError(
            f"{file}: the file changed on disk while teaching, so it was not overwritten; "
            "run teach areas again"
        )
    try:
        with atomic_write(path.resolve(), text=True) as stream:
            stream.write(bom + edited)
    except OSError as exc:
        raise TeachAreasError(f"{file}: cannot write: {exc.strerror or exc}") from None
    say(f"wrote {', '.join(f'areas.{n}.center' for n in centres)} to {file}")
    return centres


def _teach_one(
    name: str,
    areas: dict[str, Area],
    samples: Iterator[HandSample | None],
    hold_s: float,
    ask: Callable[[str], str],
    say: Callable[[str], None],
    settings: TeachSettings,
) -> Measurement | None:
    """One area, measured until kept (returned) or skipped (None); raises
    :class:`_StopTeaching` when the operator stops."""
    while True:
        answer = _answer(
            ask, f"Hold your hand still over {name}, then press Enter (s: skip, q: stop) "
        )
        choice = (answer if answer is not None else "q").strip().lower()
        if choice in ("q", "quit", "stop"):
            raise _StopTeaching
        if choice in ("s", "skip"):
            say(f"  {name}: skipped, its centre stays as it is")
            return None
        say("  waiting for the hand to hold still ...")
        try:
            measurement = measure_still_hand(samples, hold_s, settings)
        except NotMeasured as exc:
            say(f"  {name}: not measured: {exc}")
            again = _answer(ask, "Enter: skip this area, r: try again ")
            if (again or "").strip().lower() in ("r", "retry", "again"):
                continue
            return None
        warnings = list(measurement.warnings)
        inside = [
            other.name for other in areas.values()
            if other.name != name and other.contains(measurement.centre)
        ]
        if inside:
            warnings.append(
                f"the hand was inside area {inside[0]}: is this the right spot for {name}?"
            )
        shift = math.dist(measurement.centre, areas[name].center)
        say(f"  {name}: {measurement.describe()}; {100.0 * shift:.1f} cm from the old centre")
        if not warnings:
            return measurement
        for warning in warnings:
            say(f"  warning: {warning}")
        again = _answer(ask, "Enter: keep it anyway, r: measure again, s: skip this area ")
        choice = (again if again is not None else "s").strip().lower()
        if choice in ("r", "retry", "again"):
            continue
        if choice in ("s", "skip"):
            say(f"  {name}: skipped, its centre stays as it is")
            return None
        return dataclasses.replace(measurement, warnings=tuple(warnings))


def _answer(ask: Callable[[str], str], prompt: str) -> str | None:
    """The operator's answer, or None at the end of input (stdin closed)."""
    try:
        return ask(prompt)
    except EOFError:
        return None


# ---------------------------------------------------------------------- measuring


def measure_still_hand(
    samples: Iterator[HandSample | None], hold_s: float, settings: TeachSettings | None = None
) -> Measurement:
    """Wait for the hand to hold still, then average its positions over ``hold_s``.

    Lost samples are ignored (and counted during the hold). Still means: over the last
    ``still_window_s`` of sensor time, at least ``min_still_samples`` positions whose
    standard deviation is below ``still_spread_m`` on every axis. Raises
    :class:`NotMeasured` when that does not happen within ``max_wait_s`` or the hand is
    not seen during the hold, and :class:`TeachAreasError` when the samples end.
    """
    s = settings or TeachSettings()
    window: deque[tuple[float, Centre]] = deque()
    first_t: float | None = None
    still_at: float | None = None
    held: list[Centre] = []
    lost = 0
    last_data = s.wall_clock()
    for sample in samples:
        if sample is None:  # an idle tick: no frame arrived
            if s.wall_clock() - last_data > s.no_data_s:
                raise NotMeasured(f"no data from the sensor for {s.no_data_s:.0f} s")
            continue
        last_data = s.wall_clock()
        t = float(sample.t)
        position = _usable(sample)
        if still_at is None:
            if first_t is None:
                first_t = t
            if t - first_t > s.max_wait_s:
                raise NotMeasured(
                    f"the hand did not hold still within {s.max_wait_s:.0f} s (spread "
                    f"below {100.0 * s.still_spread_m:.1f} cm for "
                    f"{s.still_window_s:.1f} s)"
                )
            if position is None:
                continue
            window.append((t, position))
            while len(window) > 1 and window[1][0] <= t - s.still_window_s:
                window.popleft()
            if _still(window, t, s):
                still_at = t
            continue
        if t > still_at + hold_s + 1e-9:
            break
        if position is None:
            lost += 1
        else:
            held.append(position)
        if t >= still_at + hold_s - 1e-9:
            break
    else:
        raise TeachAreasError(
            "the sensor's data ended before the measurement did; nothing was written"
        )
    if not held:
        raise NotMeasured(f"the hand was not seen during the {hold_s:.1f} s hold")
    points = np.asarray(held)
    centre = tuple(float(v) for v in points.mean(axis=0))
    std = tuple(float(v) for v in points.std(axis=0))
    warnings = []
    if len(held) < s.min_samples:
        warnings.append(
            f"only {len(held)} hand positions (at least {s.min_samples} wanted): hold "
            "longer, or check that the sensor sees the hand"
        )
    half = len(held) // 2
    drift = math.dist(points[:half].mean(axis=0), points[half:].mean(axis=0)) if half else 0.0
    if drift > s.warn_drift_m:
        warnings.append(
            f"the hand moved about {100.0 * drift:.1f} cm during the hold (more than "
            f"{100.0 * s.warn_drift_m:.1f} cm); hold it still and measure again"
        )
    elif max(std) > s.warn_spread_m:  # a drift explains a spread; say only that
        warnings.append(
            f"the positions spread up to {100.0 * max(std):.1f} cm (more than "
            f"{100.0 * s.warn_spread_m:.1f} cm): the sensor sees the hand poorly here"
        )
    if lost > len(held):
        warnings.append(f"the hand was lost in {lost} of {lost + len(held)} samples")
    return Measurement(centre, std, len(held), lost, tuple(warnings))  # type: ignore[arg-type]


def _usable(sample: HandSample) -> Centre | None:
    if sample.position is None:
        return None
    x, y, z = (float(v) for v in sample.position)
    return (x, y, z) if all(math.isfinite(v) for v in (x, y, z)) else None


def _still(window: Sequence[tuple[float, Centre]], t: float, s: TeachSettings) -> bool:
    if len(window) < s.min_still_samples or t - window[0][0] < s.still_window_s - 1e-9:
        return False
    points = np.asarray([p for _, p in window])
    return bool(points.std(axis=0).max() <= s.still_spread_m)


def _rounded(centre: Sequence[float]) -> Centre:
    x, y, z = (float(format_metres(v)) for v in centre)
    return (x, y, z)


# ---------------------------------------------------------------------- the workcell file


def _read_bytes(path: Path, file: str) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise TeachAreasError(f"{file}: no such file; check the path") from None
    except OSError as exc:
        raise TeachAreasError(f"{file}: cannot read: {exc.strerror or exc}") from None


def _decode(raw: bytes, file: str) -> tuple[str, str]:
    """(byte-order mark or "", text) with line endings untouched."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise TeachAreasError(f"{file}: not UTF-8 text; save it as UTF-8") from None
    return (_BOM, text[1:]) if text.startswith(_BOM) else ("", text)


def _valid_workcell(path: Path, host: PluginHost) -> Workcell:
    from reachflow.workcell import WorkcellInvalid, check_workcell

    result = check_workcell(path, host)
    if result.workcell is None:
        raise WorkcellInvalid(result.diagnostics)
    return result.workcell


def _chosen_areas(in_file: list[str], wanted: Iterable[str] | None, file: str) -> list[str]:
    if wanted is None:
        return in_file
    chosen = list(dict.fromkeys(wanted))
    for name in chosen:
        if name not in in_file:
            raise TeachAreasError(
                f"{file}: areas: no area named {name!r}{did_you_mean(name, in_file)} "
                f"(the file has {', '.join(in_file)})"
            )
    if not chosen:
        raise TeachAreasError("name at least one area to teach, or none to teach them all")
    return chosen


def _edited_text(text: str, file: str, centres: dict[str, Centre]) -> str:
    """``text`` with the numbers of each ``areas.NAME.center`` replaced, nothing else."""
    edits = {
        ("areas", name, "center"): [format_metres(v) for v in centre]
        for name, centre in centres.items()
    }
    try:
        return replace_numbers(text, file, edits)
    except YamlEditError as exc:
        raise TeachAreasError(str(exc)) from None


def _check_editable(text: str, file: str, names: list[str]) -> None:
    """Refuse, before anything is measured, a centre that cannot be changed in place
    (written through an anchor or a ``<<:`` merge, or not three plain numbers)."""
    try:
        number_spans(text, file, {("areas", name, "center"): 3 for name in names})
    except YamlEditError as exc:
        raise TeachAreasError(str(exc)) from None


def _check_edit(
    path: Path,
    file: str,
    edited: str,
    original: str,
    changes: Mapping[tuple[str, ...], Sequence[float]],
    host: PluginHost,
    say: Callable[[str], None],
) -> None:
    """Refuse an edit that changed more than the numbers at ``changes``' key paths
    (added where the file lacked them), or leaves an invalid workcell. Shared with the
    calibration commands, which write ``frame:`` and a robot's base pose."""
    from reachflow.workcell import WorkcellInvalid, check_workcell
    from reachflow.workcell.yaml_loader import parse_yaml

    def refuse(detail: str) -> TeachAreasError:
        return TeachAreasError(
            f"{file}: not written, the edited workcell would be invalid: {detail}"
        )

    try:
        expected = parse_yaml(original, file).data
        got = parse_yaml(edited.removeprefix(_BOM), file).data
    except WorkcellInvalid as exc:
        raise refuse(exc.diagnostics[0].format()) from None
    for key_path, values in changes.items():
        parent = expected
        for part in key_path[:-1]:
            parent = parent.setdefault(part, {})
        parent[key_path[-1]] = list(values)
    if got != expected:
        what = ", ".join(".".join(key_path) for key_path in changes)
        raise refuse(f"the edit changed more than {what} (this is a bug: report it)")
    result = _check_text(path, file, edited, host)
    diagnostics: list[Diagnostic] = [dataclasses.replace(d, file=file) for d in result.diagnostics]
    errors = [d for d in diagnostics if d.is_error]
    if errors:
        raise refuse(errors[0].format())
    before = {(d.key_path, d.message) for d in check_workcell(path, host).warnings}
    for d in diagnostics:
        if (d.key_path, d.message) not in before:
            say(d.format())


def _check_text(path: Path, file: str, text: str, host: PluginHost) -> ValidationResult:
    """Validate ``text`` as if it were the file: a temporary copy beside it, so relative
    paths in it resolve the same."""
    from reachflow.workcell import check_workcell

    try:
        fd, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".check.yaml",
                                    dir=path.resolve().parent)
    except OSError as exc:
        raise TeachAreasError(f"{file}: cannot write beside it: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as stream:
            stream.write(text)
        return check_workcell(temp, host)
    finally:
        with contextlib.suppress(OSError):
            os.unlink(temp)
