"""Workcell files: load, validate (with located errors) and describe them as a schema.

::

    from reachflow.workcell import load_workcell, validate_file, composed_schema

    workcell = load_workcell("qc.yaml", host)       # raises WorkcellInvalid
    for d in validate_file("qc.yaml", host):         # errors and warnings
        print(d.format())                            # qc.yaml:14:5: areas.N.radius: ...

The format is described in docs/workcell.md; the phases in
:mod:`reachflow.workcell.validate`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from reachflow.workcell.errors import Diagnostic, WorkcellInvalid, WorkcellProblem
from reachflow.workcell.model import FORMAT_VERSION, Workcell

if TYPE_CHECKING:
    from collections.abc import Sequence

    from reachflow.host import PluginHost
    from reachflow.workcell.overrides import Override
    from reachflow.workcell.validate import ValidationResult

# The validator (jsonschema, the YAML loader) is imported on first use, so that importing
# reachflow.workcell.model from the run graph stays cheap.


def check_workcell(
    path: str | Path, host: PluginHost, overrides: Sequence[Override] = ()
) -> ValidationResult:
    """The workcell (None when an error was found) and every diagnostic, warnings too;
    ``overrides`` (``--set KEY=VALUE``, :mod:`reachflow.workcell.overrides`) are applied
    to the file's data before any check."""
    from reachflow.workcell.validate import check_workcell as check

    return check(path, host, overrides)


def load_workcell(path: str | Path, host: PluginHost) -> Workcell:
    """The validated workcell in ``path``; raises :class:`WorkcellInvalid` carrying every
    diagnostic when any error is found (warnings alone do not stop loading; use
    :func:`check_workcell` to see them too)."""
    result = check_workcell(path, host)
    if result.workcell is None:
        raise WorkcellInvalid(result.diagnostics)
    return result.workcell


def validate_file(
    path: str | Path, host: PluginHost, overrides: Sequence[Override] = ()
) -> list[Diagnostic]:
    """Every error and warning in ``path``, in file order; empty when the file is clean.

    Never raises for a mistake in the file (unreadable, not YAML, invalid ...).
    """
    return check_workcell(path, host, overrides).diagnostics


def composed_schema(host: PluginHost) -> dict[str, Any]:
    """The workcell JSON Schema with every installed component type's options, for
    editors (``reachflow schema`` prints it)."""
    from reachflow.workcell.schema import composed_schema as compose

    return compose(host)


def __getattr__(name: str) -> Any:
    if name == "ValidationResult":
        from reachflow.workcell.validate import ValidationResult

        return ValidationResult
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "FORMAT_VERSION",
    "Diagnostic",
    "ValidationResult",
    "Workcell",
    "WorkcellInvalid",
    "WorkcellProblem",
    "check_workcell",
    "composed_schema",
    "load_workcell",
    "validate_file",
]
