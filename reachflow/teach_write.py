"""Writing measured numbers into a workcell the way ``teach areas`` does, for the
calibration commands (``teach frame``, ``teach base``).

The same promises hold, from the same code (:mod:`reachflow.teach_areas`'s file
helpers): the file is read once at the start and must be valid then; only the numbers
of the keys written change, and a key the file lacks is added in the style of the
mapping it joins (:mod:`reachflow.workcell.insert`); the edited text must read back as
exactly the old data with the new numbers and pass validation; a file changed on disk
meanwhile is not overwritten; the write is atomic.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from reachflow.calibration.rigid import RigidTransform, rotation_angle_deg
from reachflow.files import atomic_write
from reachflow.teach_areas import (
    TeachAreasError,
    _answer,
    _check_edit,
    _decode,
    _read_bytes,
    _valid_workcell,
    format_metres,
)
from reachflow.workcell.edit import KeyPath, YamlEditError
from reachflow.workcell.insert import set_number_lists

if TYPE_CHECKING:
    from reachflow.host import PluginHost
    from reachflow.workcell.model import Workcell

NumberTexts = Mapping[KeyPath, Sequence[str]]
"""Key path -> the numbers to write there, as the text the file gets."""


class WorkcellFile:
    """A workcell file as it was when a teach command started: valid, and editable."""

    def __init__(self, path: Path, host: PluginHost) -> None:
        self.path = Path(path)
        self.file = str(path)
        self.host = host
        self.original = _read_bytes(self.path, self.file)
        self.bom, self.text = _decode(self.original, self.file)
        self.workcell: Workcell = _valid_workcell(self.path, host)

    def data(self) -> dict[str, Any]:
        """The file's data as written (no defaults filled in)."""
        from reachflow.workcell.yaml_loader import parse_yaml

        return parse_yaml(self.text, self.file).data

    def written(self, key_path: KeyPath) -> Any:
        """The value at ``key_path`` as the file writes it, or None when it does not."""
        node: Any = self.data()
        for part in key_path:
            if not isinstance(node, dict) or part not in node:
                return None
            node = node[part]
        return node

    def holds(self, numbers: NumberTexts) -> bool:
        """Whether the file already writes exactly these numbers at every key path."""
        for path, texts in numbers.items():
            old = self.written(path)
            if not isinstance(old, list) or len(old) != len(texts):
                return False
            if any(isinstance(o, bool) or not isinstance(o, int | float)
                   or float(o) != float(t) for o, t in zip(old, texts, strict=True)):
                return False
        return True

    def offer(
        self,
        numbers: NumberTexts,
        *,
        unchanged: str,
        assume_yes: bool,
        ask: Callable[[str], str],
        say: Callable[[str], None],
        command: str,
    ) -> bool:
        """Write ``numbers`` unless the file already holds them (``unchanged`` is said)
        or the operator does not answer yes; True when written."""
        names = ", ".join(".".join(path) for path in numbers)
        if self.holds(numbers):
            say(f"{unchanged}; {self.file} not changed")
            return False
        if not assume_yes:
            answer = _answer(ask, f"Write {names} to {self.file}? [y/N] ")
            if (answer or "").strip().lower() not in ("y", "yes"):
                say(f"not written; {self.file} not changed")
                return False
        self.write(numbers, say, command)
        say(f"wrote {names} to {self.file}")
        return True

    def check_editable(self, key_paths: Mapping[KeyPath, int]) -> None:
        """Refuse, before anything is measured, keys that cannot be set on their own
        (an anchor, a merge, a list that is not so many plain numbers)."""
        self._edited({path: ["0"] * count for path, count in key_paths.items()})

    def write(self, numbers: NumberTexts, say: Callable[[str], None], command: str) -> None:
        """Write ``numbers`` (replacing or adding each key) after every check passed.

        ``command`` names the command in the message when the file changed meanwhile.
        """
        edited = self._edited(numbers)
        changes = {path: [float(v) for v in values] for path, values in numbers.items()}
        _check_edit(self.path, self.file, self.bom + edited, self.text, changes, self.host, say)
        if _read_bytes(self.path, self.file) != self.original:
            raise TeachAreasError(
                f"{self.file}: the file changed on disk meanwhile, so it was not "
                f"overwritten; run {command} again"
            )
        try:
            with atomic_write(self.path.resolve(), text=True) as stream:
                stream.write(self.bom + edited)
        except OSError as exc:
            raise TeachAreasError(f"{self.file}: cannot write: {exc.strerror or exc}") from None

    def _edited(self, numbers: NumberTexts) -> str:
        try:
            return set_number_lists(self.text, self.file, numbers)
        except YamlEditError as exc:
            raise TeachAreasError(str(exc)) from None


def add_teach_parser(
    what: argparse._SubParsersAction,
    name: str,
    func: Callable[[argparse.Namespace], int],
    *,
    help: str,
    description: str,
) -> argparse.ArgumentParser:
    """A ``teach NAME WORKCELL [--yes]`` command under the core's ``teach``; the caller
    adds its own options."""
    p = what.add_parser(name, help=help, description=description)
    p.add_argument("workcell", type=Path)
    p.add_argument("--yes", "-y", action="store_true", help="write without asking")
    p.set_defaults(func=func)
    return p


def pose_numbers(key: str, pose: RigidTransform) -> dict[KeyPath, list[str]]:
    """``KEY_position`` and ``KEY_rpy_deg`` (``frame.sensor``, ``robot.base``) as the
    file gets them: millimetres and hundredths of a degree."""
    *parents, stem = key.split(".")
    return {
        (*parents, f"{stem}_position"): [format_metres(v) for v in pose.position],
        (*parents, f"{stem}_rpy_deg"): [format_degrees(v) for v in pose.rpy_deg],
    }


def pose_lines(
    key: str, pose: RigidTransform, old_position: object, old_angles: object
) -> list[str]:
    """Two lines showing a pose to be written under ``key`` (``frame.sensor``,
    ``robot.base``) and, when the file has one, how far it is from the file's."""
    position = ", ".join(format_metres(v) for v in pose.position)
    angles = ", ".join(format_degrees(v) for v in pose.rpy_deg)
    shift = turn = ""
    if _triple(old_position):
        rpy = old_angles if _triple(old_angles) else [0.0, 0.0, 0.0]
        old = RigidTransform.from_position_rpy(old_position, rpy)  # type: ignore[arg-type]
        was = ", ".join(format_metres(v) for v in old.position)
        shift = f" (was [{was}], {1000 * math.dist(old.position, pose.position):.1f} mm away)"
        turn = f" ({rotation_angle_deg(old.rotation, pose.rotation):.2f}° from the file's)"
    return [f"  {key}_position: [{position}] m{shift}", f"  {key}_rpy_deg: [{angles}]{turn}"]


def _triple(value: object) -> bool:
    return isinstance(value, list) and len(value) == 3 and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    )


def format_degrees(value: float) -> str:
    """A hundredth of a degree (0.35 mm at 2 m): ``6.00``, never ``-0.00``."""
    text = f"{round(float(value), 2):.2f}"
    return "0.00" if text == "-0.00" else text
