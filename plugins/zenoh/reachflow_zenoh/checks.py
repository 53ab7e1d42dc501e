"""``reachflow validate`` refuses a workcell name that cannot be part of a Zenoh key.

The ``zenoh`` output publishes on ``<prefix>/<name>/events/<type>`` and the ``zenoh``
sensor's default key is ``reachflow/<name>/hand``: a name with ``/``, a wildcard
character or a space would put events on another workcell's keys, or on none. Said
before anything opens, at the line of ``name:``.
"""

from __future__ import annotations

from reachflow.api import Workcell, WorkcellProblem
from reachflow_zenoh.output import key_chunk_problem


def name_problems(workcell: Workcell) -> list[WorkcellProblem]:
    """An error at ``name`` when a zenoh component would build a key from it."""
    uses_name = any(c.type == "zenoh" for c in workcell.outputs) or (
        workcell.sensor.type == "zenoh" and "key" not in workcell.sensor.options
    )
    problem = key_chunk_problem(workcell.name) if uses_name else None
    if problem is None:
        return []
    return [WorkcellProblem(
        ("name",),
        f"{workcell.name!r} cannot be part of a Zenoh key ({problem}); the zenoh "
        "components publish on keys made from it: rename the workcell",
    )]
