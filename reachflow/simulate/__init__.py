"""The simulated operator: reaches between a workcell's areas, seen through a noisy sensor.

- :mod:`~reachflow.simulate.params`: :class:`OperatorParams`, the knobs.
- :mod:`~reachflow.simulate.paths`, :mod:`~reachflow.simulate.operator`: the noise-free
  hand (minimum-jerk reaches that pass above other areas, dwells), reusable by a physics
  simulator.
- :mod:`~reachflow.simulate.sensor`: rate, jitter, dropouts, depth outliers.
- :mod:`~reachflow.simulate.session`: :func:`simulate_session` → :class:`Session`.
- :mod:`~reachflow.simulate.csvfile`: :func:`write_csv` (the positions CSV contract).
- :mod:`~reachflow.simulate.source`: the ``simulated-operator`` sensor component.

Names are re-exported lazily so that importing the source component (which the host
does when it loads the built-ins) does not import numpy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from reachflow.simulate.csvfile import read_csv, write_csv
    from reachflow.simulate.operator import OperatorPlan, ReachRecord, Visit
    from reachflow.simulate.options import simulate_for_workcell
    from reachflow.simulate.params import OperatorParams
    from reachflow.simulate.session import Session, simulate_session

_EXPORTS = {
    "OperatorParams": "reachflow.simulate.params",
    "OperatorPlan": "reachflow.simulate.operator",
    "ReachRecord": "reachflow.simulate.operator",
    "Visit": "reachflow.simulate.operator",
    "Session": "reachflow.simulate.session",
    "simulate_session": "reachflow.simulate.session",
    "simulate_for_workcell": "reachflow.simulate.options",
    "write_csv": "reachflow.simulate.csvfile",
    "read_csv": "reachflow.simulate.csvfile",
}

__all__ = [
    "OperatorParams",
    "OperatorPlan",
    "ReachRecord",
    "Session",
    "Visit",
    "read_csv",
    "simulate_for_workcell",
    "simulate_session",
    "write_csv",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
