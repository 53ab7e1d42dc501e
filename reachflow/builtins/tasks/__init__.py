"""Built-in task supervisors: what the robot does next.

``reachflow.builtin`` imports the classes from here; each lives in its own module.
"""

from __future__ import annotations

from reachflow.builtins.tasks.cycle import CycleTask
from reachflow.builtins.tasks.pendant import PendantTask
from reachflow.builtins.tasks.quality_control import QualityControlTask

__all__ = ["CycleTask", "PendantTask", "QualityControlTask"]
