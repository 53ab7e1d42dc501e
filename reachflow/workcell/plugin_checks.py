"""Phase 7: checks across components that plugins make (``reachflow_check_workcell``).

Only a plugin knows how its component fits the rest of a workcell (a robot whose mode
decides which tasks make sense). Such checks belong in validation, not in ``open()``:
there they would fail a run after other components opened, without a line to point at,
and ``reachflow validate`` would pass a file that cannot run. Each implementation is
called on its own, so one plugin that raises is reported with its name and the others'
problems are still found.
"""

from __future__ import annotations

from reachflow.host import PluginHost
from reachflow.workcell.errors import Diagnostic, WorkcellProblem, format_key_path
from reachflow.workcell.model import Workcell
from reachflow.workcell.yaml_loader import Locations


def plugin_checks(
    workcell: Workcell, host: PluginHost, locations: Locations, file: str
) -> list[Diagnostic]:
    """Every plugin's problems with ``workcell``, located in ``file``."""
    found: list[Diagnostic] = []
    for plugin, check in host.workcell_checks():
        try:
            problems = list(check(workcell) or [])
            if not all(isinstance(p, WorkcellProblem) for p in problems):
                raise TypeError("returned something other than a list of WorkcellProblem")
        except Exception as exc:  # a broken check must not hide the others' problems
            found.append(_plugin_failed(plugin, exc, file))
            continue
        for problem in problems:
            path = tuple(problem.path)
            pos = locations.key(path) if problem.at_key else locations.value(path)
            found.append(
                Diagnostic(file, pos.line, pos.col, format_key_path(path), problem.message,
                           problem.severity)
            )
    return found


def _plugin_failed(plugin: str, exc: Exception, file: str) -> Diagnostic:
    return Diagnostic(
        file, 1, 1, "",
        f"plugin '{plugin}' failed to check the workcell: {type(exc).__name__}: "
        f"{exc}; this is a bug in that plugin: report it to its author",
    )
