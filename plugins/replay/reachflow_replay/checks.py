"""``reachflow validate`` says so when the file a replay would read is not there.

Without this, ``validate`` said "valid" and ``run`` then failed on the missing
session CSV of the demo. A missing recording is a warning, not an error, because a
step is often expected to make it before the run (``make demo`` simulates the session
first): the warning names that step, ``reachflow simulate`` for a positions CSV and
``reachflow record`` for a frames folder. Only existence is checked (a stat); reading
the file is the replay's job when it opens.
"""

from __future__ import annotations

from reachflow.api import WorkcellProblem

WARNING = "warning"


def missing_recordings(workcell: object) -> list[WorkcellProblem]:
    """A warning for each recording the workcell's replay sensor names that is absent."""
    sensor = workcell.sensor  # type: ignore[attr-defined]
    if sensor.type != "replay":
        return []
    problems = []
    file = workcell.path.name if workcell.path is not None else "WORKCELL"  # type: ignore[attr-defined]
    for option in ("positions", "frames", "bag"):
        value = sensor.options.get(option)
        if not isinstance(value, str):
            continue
        path = workcell.resolve(value)  # type: ignore[attr-defined]
        if path.exists():
            continue
        make = (
            f"write one with `reachflow simulate {file} --out {value}` or `reachflow record`"
            if option == "positions"
            else "record one with `reachflow record`" if option == "frames"
            else "point it at a ROS bag"
        )
        problems.append(WorkcellProblem(
            ("sensor", option),
            f"{path} does not exist yet (relative paths resolve against the workcell's "
            f"folder); `reachflow run` needs it: {make}",
            severity=WARNING,
        ))
    return problems
