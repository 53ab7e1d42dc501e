"""Checks of the names a component's options refer to, with did-you-mean advice.

Components check their own references at ``open()`` (the workcell validator cannot know
which options name joint states), and say what is valid so the user can fix the file.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from reachflow.workcell.errors import did_you_mean

_LISTED = 12
"""Name at most this many valid choices; a longer list would drown the advice."""


def unknown_name(key: str, name: object, what: str, valid: Iterable[str]) -> str:
    """One line: ``key: unknown joint state 'qc1_inn'; did you mean 'qc1_in'? valid: …``."""
    choices = list(valid)
    message = f"{key}: unknown {what} {name!r}" + did_you_mean(str(name), choices)
    if not choices:
        return f"{message}; the workcell defines no {what}s"
    shown = ", ".join(choices[:_LISTED]) + (", …" if len(choices) > _LISTED else "")
    return f"{message} (valid: {shown})"


def route(motions: Mapping[str, Sequence[str]], start: str, end: str) -> tuple[str, ...]:
    """Waypoints from ``start`` to ``end``: a workcell motion that begins at ``start``
    and ends at ``end`` if one exists (the first in file order), else ``(start, end)``.

    Workcell motions carry the via-points a user recorded to get around fixtures, so they
    are preferred over the straight joint-space line.
    """
    for waypoints in motions.values():
        if len(waypoints) >= 2 and waypoints[0] == start and waypoints[-1] == end:
            return tuple(waypoints)
    return (start, end)
