"""Writing a session as the positions CSV that ``sensor: {type: replay, positions: ...}`` reads.

The contract (DESIGN.md, "Positions replay"): a header ``t,x,y,z``; ``t`` in seconds,
``x,y,z`` in metres in the workcell frame; all three empty where the hand was lost.
The file is written to a temporary file beside the target and renamed over it, so a
reader never sees half a session.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from reachflow.files import atomic_write
from reachflow.simulate.session import POSITION_DECIMALS, TIME_DECIMALS, Session

HEADER = "t,x,y,z"


def write_csv(path: str | Path, session: Session) -> Path:
    """Write ``session`` to ``path`` atomically; returns the path written.

    :raises OSError: the folder does not exist or is not writable.
    """
    path = Path(path)
    lines = [HEADER]
    for t, p in session.rows():
        if p is None:
            lines.append(f"{t:.{TIME_DECIMALS}f},,,")
        else:
            x, y, z = (f"{v:.{POSITION_DECIMALS}f}" for v in p)
            lines.append(f"{t:.{TIME_DECIMALS}f},{x},{y},{z}")
    text = "\n".join(lines) + "\n"
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(
            f"cannot write {path}: the folder {folder} does not exist; create it first"
        )
    with atomic_write(path, text=True) as f:
        f.write(text)
    return path


def read_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a positions CSV back: ``(times (N,), positions (N, 3) with NaN rows for lost)``.

    A plain reader for tools and tests; the replay source is the validating one.

    :raises ValueError: wrong header, wrong column count, or partly empty positions,
        naming the file and line.
    """
    path = Path(path)
    times: list[float] = []
    rows: list[list[float]] = []
    with path.open(encoding="utf-8") as f:
        header = f.readline().strip()
        if header != HEADER:
            raise ValueError(f"{path}:1: header is {header!r}; expected {HEADER!r}")
        for number, line in enumerate(f, start=2):
            fields = line.strip().split(",")
            if fields == [""]:
                continue
            if len(fields) != 4:
                raise ValueError(f"{path}:{number}: expected 4 fields t,x,y,z, got {len(fields)}")
            xyz = fields[1:]
            empty = [v == "" for v in xyz]
            if any(empty) and not all(empty):
                raise ValueError(f"{path}:{number}: x, y and z must be all given or all empty")
            times.append(float(fields[0]))
            rows.append([float("nan")] * 3 if all(empty) else [float(v) for v in xyz])
    return np.array(times), np.array(rows, dtype=float).reshape(-1, 3)
