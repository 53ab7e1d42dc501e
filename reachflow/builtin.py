"""The built-in plugin: reachflow's own component types, registered like any plugin's.

Going through the same hook as third-party plugins keeps that hook honest: the two
prediction methods are ``predictor`` types here, exactly as a plugin's method would be.
"""

from __future__ import annotations

from reachflow import hookimpl
from reachflow.components import Component


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    from reachflow.builtins.event_log import EventLog
    from reachflow.builtins.kinematic import KinematicRobot
    from reachflow.builtins.marker import ColourMarker
    from reachflow.builtins.tasks import CycleTask, PendantTask, QualityControlTask
    from reachflow.prediction.fused import FusedPredictor
    from reachflow.prediction.thesis import AlignedThesisPredictor, ThesisPredictor
    from reachflow.simulate.source import SimulatedOperatorSource

    return [
        EventLog,
        KinematicRobot,
        ColourMarker,
        CycleTask,
        PendantTask,
        QualityControlTask,
        SimulatedOperatorSource,
        FusedPredictor,
        ThesisPredictor,
        AlignedThesisPredictor,
    ]
