"""The motion library: one Gaussian mixture per motion class, persisted without pickle.

A motion class is an (origin area, target area) pair. The file is a NumPy ``.npz``
whose every member is a plain numeric array, plus one unicode array holding a JSON
header (format name, version, method, the areas it was learnt for, the class list).
It is loaded with ``allow_pickle=False`` and checked completely before anything is
returned, so a corrupt, foreign or mismatched file is refused, never half-loaded.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from reachflow.files import atomic_write
from reachflow.geometry import Area
from reachflow.prediction.gmm import Mixture

FORMAT_NAME = "reachflow-motion-library"
FORMAT_VERSION = 1
GEOMETRY_TOLERANCE = 1e-9
ZIP_MAGIC = b"PK\x03\x04"


class LibraryError(Exception):
    """A motion library file cannot be used; the message names the file, the problem and the fix."""


@dataclass(eq=False)
class MotionClass:
    """One learnt motion: where it starts, where it ends, and its model."""

    origin: str
    target: str
    mixture: Mixture
    demonstrations: list[np.ndarray] = field(default_factory=list)
    """The reaches the model was fitted from, oldest first (the fused method keeps a few
    to refit as later reaches arrive)."""
    reaches: int = 1
    """Completed reaches of this class seen so far, the demonstration included."""

    @property
    def key(self) -> tuple[str, str]:
        return (self.origin, self.target)


class MotionLibrary:
    """Motion classes by (origin, target), for one method and one set of areas.

    ``dirty`` is True when the library changed since it was loaded or saved.
    """

    def __init__(self, method: str, areas: Mapping[str, Area]) -> None:
        self.method = method
        self.areas = dict(areas)
        self._classes: dict[tuple[str, str], MotionClass] = {}
        self.dirty = False
        self.revision = 0
        """Bumped on every change, so predictors can cache per-origin arrays."""

    def __len__(self) -> int:
        return len(self._classes)

    def __iter__(self) -> Iterator[MotionClass]:
        return iter(self._classes.values())

    def get(self, origin: str | None, target: str) -> MotionClass | None:
        if origin is None:
            return None
        return self._classes.get((origin, target))

    def from_origin(self, origin: str | None) -> list[MotionClass]:
        """Classes starting at ``origin``; every class when the origin is unknown."""
        if origin is None:
            return list(self._classes.values())
        return [c for c in self._classes.values() if c.origin == origin]

    def put(self, motion: MotionClass) -> None:
        """Add or replace a class."""
        self._classes[motion.key] = motion
        self.dirty = True
        self.revision += 1

    def snapshot(self) -> MotionLibrary:
        """A copy of the library as it is now, sharing its classes (a class is replaced,
        never changed): what a save on the learner's thread writes while this one goes
        on changing."""
        copy = MotionLibrary(self.method, self.areas)
        copy._classes = dict(self._classes)
        copy.revision = self.revision
        copy.dirty = self.dirty
        return copy

    # ------------------------------------------------------------------ persistence

    def save(self, path: str | Path) -> None:
        """Write to ``path`` atomically: a temp file in the same folder, fsync, replace."""
        path = Path(path)
        arrays: dict[str, np.ndarray] = {}
        classes: list[dict[str, Any]] = []
        for i, motion in enumerate(self._classes.values()):
            arrays[f"c{i}_weights"] = motion.mixture.weights
            arrays[f"c{i}_means"] = motion.mixture.means
            arrays[f"c{i}_precisions_cholesky"] = motion.mixture.precisions_cholesky
            for j, demo in enumerate(motion.demonstrations):
                arrays[f"c{i}_demo{j}"] = np.asarray(demo, dtype=float)
            classes.append(
                {
                    "origin": motion.origin,
                    "target": motion.target,
                    "reaches": motion.reaches,
                    "demonstrations": len(motion.demonstrations),
                }
            )
        header = {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "method": self.method,
            "areas": [_area_record(a) for a in self.areas.values()],
            "classes": classes,
        }
        arrays["header"] = np.array(json.dumps(header))
        _write_atomically(path, arrays)
        self.dirty = False

    @classmethod
    def load(
        cls, path: str | Path, areas: Mapping[str, Area], *, method: str | None = None
    ) -> MotionLibrary:
        """Read a library written by :meth:`save`, for these ``areas`` (and ``method``).

        :raises LibraryError: unreadable, not a reachflow library, from a newer format,
            learnt for other areas or another method, or with inconsistent arrays.
        """
        path = Path(path)
        members = _read_members(path)
        header = _read_header(path, members)
        if method is not None and header["method"] != method:
            raise LibraryError(
                f"{path}: motion library was learnt by prediction method "
                f"{header['method']!r}, not {method!r}; set prediction.method: "
                f"{header['method']} or delete the file to relearn"
            )
        _check_areas(path, header["areas"], areas)
        library = cls(header["method"], areas)
        for i, record in enumerate(header["classes"]):
            library._classes_put_checked(path, i, record, members)
        library.dirty = False
        return library

    def _classes_put_checked(
        self, path: Path, index: int, record: Any, members: dict[str, np.ndarray]
    ) -> None:
        bad = f"{path}: motion library is damaged (class {index}"
        fix = "delete the file to relearn"
        if not isinstance(record, dict):
            raise LibraryError(f"{bad} record is not an object); {fix}")
        origin, target = record.get("origin"), record.get("target")
        reaches, n_demos = record.get("reaches"), record.get("demonstrations")
        if not (isinstance(origin, str) and isinstance(target, str)):
            raise LibraryError(f"{bad} has no origin/target names); {fix}")
        if origin not in self.areas or target not in self.areas:
            raise LibraryError(f"{bad} names an unknown area); {fix}")
        if not (_is_count(reaches) and _is_count(n_demos)):
            raise LibraryError(f"{bad} has bad counts); {fix}")
        if (origin, target) in self._classes:
            raise LibraryError(f"{bad} repeats {origin}->{target}); {fix}")
        try:
            weights = _numeric(members, f"c{index}_weights", 1)
            means = _numeric(members, f"c{index}_means", 2)
            chol = _numeric(members, f"c{index}_precisions_cholesky", 3)
            demos = [_numeric(members, f"c{index}_demo{j}", 2) for j in range(n_demos)]
            mixture = Mixture(weights, means, chol)
        except (KeyError, ValueError) as exc:
            raise LibraryError(f"{bad}: {exc}); {fix}") from None
        diag = np.diagonal(chol, axis1=1, axis2=2)
        if (
            means.shape[0] == 0
            or np.any(weights <= 0)
            or abs(weights.sum() - 1.0) > 1e-6
            or np.any(diag <= 0)
            or any(d.shape[1:] != (3,) for d in demos)
        ):
            raise LibraryError(f"{bad} has an invalid mixture); {fix}")
        self._classes[(origin, target)] = MotionClass(origin, target, mixture, demos, reaches)


def _is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _area_record(area: Area) -> dict[str, Any]:
    return {
        "name": area.name,
        "center": [float(c) for c in area.center],
        "radius": float(area.radius),
        "height": float(area.height),
    }


def _write_atomically(path: Path, arrays: dict[str, np.ndarray]) -> None:
    folder = path.parent if str(path.parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as handle:
        np.savez(handle, **arrays)


def _read_members(path: Path) -> dict[str, np.ndarray]:
    """Every member of the .npz as an array, or LibraryError; pickled members are refused."""
    if not path.is_file():
        raise LibraryError(f"{path}: motion library file not found; check prediction.library")
    with path.open("rb") as handle:
        magic = handle.read(4)
    if len(magic) < 4:
        raise LibraryError(f"{path}: motion library is empty or truncated; delete it to relearn")
    if magic != ZIP_MAGIC:
        raise LibraryError(
            f"{path}: not a reachflow motion library (not an .npz archive); point "
            "prediction.library at a file reachflow wrote, or delete it to relearn"
        )
    try:
        with np.load(path, allow_pickle=False) as npz:
            return {name: npz[name] for name in npz.files}
    except LibraryError:
        raise
    except ValueError as exc:
        if "pickle" in str(exc).lower():
            raise LibraryError(
                f"{path}: motion library contains pickled (object) data, which reachflow "
                "never loads; delete the file to relearn"
            ) from None
        raise LibraryError(
            f"{path}: motion library is unreadable ({exc}); delete the file to relearn"
        ) from None
    except (OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise LibraryError(
            f"{path}: motion library is unreadable or truncated ({type(exc).__name__}); "
            "delete the file to relearn"
        ) from None


def _read_header(path: Path, members: dict[str, np.ndarray]) -> dict[str, Any]:
    foreign = (
        f"{path}: not a reachflow motion library; point prediction.library at a file "
        "reachflow wrote, or at a new file name to start learning"
    )
    raw = members.get("header")
    if raw is None or raw.dtype.kind != "U" or raw.shape != ():
        raise LibraryError(foreign)
    try:
        header = json.loads(str(raw))
    except json.JSONDecodeError:
        raise LibraryError(foreign) from None
    if not isinstance(header, dict) or header.get("format") != FORMAT_NAME:
        raise LibraryError(foreign)
    version = header.get("version")
    if version != FORMAT_VERSION:
        raise LibraryError(
            f"{path}: motion library format version {version!r} is not supported "
            f"(this reachflow reads version {FORMAT_VERSION}); upgrade reachflow or "
            "delete the file to relearn"
        )
    if not isinstance(header.get("method"), str):
        raise LibraryError(f"{path}: motion library has no method name; delete it to relearn")
    if not isinstance(header.get("areas"), list) or not isinstance(header.get("classes"), list):
        raise LibraryError(f"{path}: motion library header is incomplete; delete it to relearn")
    return header


def _check_areas(path: Path, recorded: list[Any], areas: Mapping[str, Area]) -> None:
    fix = "restore the areas it was learnt for, or delete the file to relearn"
    by_name: dict[str, Any] = {}
    for record in recorded:
        if not isinstance(record, dict) or not isinstance(record.get("name"), str):
            raise LibraryError(f"{path}: motion library header is damaged; delete it to relearn")
        by_name[record["name"]] = record
    missing = sorted(set(by_name) - set(areas))
    added = sorted(set(areas) - set(by_name))
    if missing or added:
        what = []
        if missing:
            what.append(f"area(s) {', '.join(missing)} no longer in the workcell")
        if added:
            what.append(f"new area(s) {', '.join(added)}")
        raise LibraryError(
            f"{path}: motion library was learnt for other areas ({'; '.join(what)}); {fix}"
        )
    for name, area in areas.items():
        record = by_name[name]
        try:
            same = (
                np.allclose(record["center"], area.center, rtol=0, atol=GEOMETRY_TOLERANCE)
                and abs(float(record["radius"]) - area.radius) <= GEOMETRY_TOLERANCE
                and abs(float(record["height"]) - area.height) <= GEOMETRY_TOLERANCE
            )
        except (KeyError, TypeError, ValueError):
            raise LibraryError(
                f"{path}: motion library header is damaged; delete it to relearn"
            ) from None
        if not same:
            raise LibraryError(
                f"{path}: motion library was learnt for a different area {name!r} "
                f"(centre, radius or height changed); {fix}"
            )


def _numeric(members: dict[str, np.ndarray], name: str, ndim: int) -> np.ndarray:
    if name not in members:
        raise KeyError(f"missing array {name}")
    array = members[name]
    if array.dtype.kind != "f" or array.ndim != ndim or not np.all(np.isfinite(array)):
        raise ValueError(f"array {name} is not a finite float array of {ndim} dimensions")
    return np.ascontiguousarray(array, dtype=float)
