"""Motion library and prediction methods.

``make_predictor`` builds the method a workcell's ``prediction:`` block asks for, among
the registered ``predictor`` types: ``fused`` (the default) or ``thesis`` (the thesis as
written, the reference), built in, or one a plugin adds.
"""

from __future__ import annotations

from reachflow.prediction.base import Decision, Predictor, SampleWindow
from reachflow.prediction.factory import make_predictor, predictor_class
from reachflow.prediction.library import LibraryError, MotionClass, MotionLibrary
from reachflow.prediction.options import PredictionOptionsError

__all__ = [
    "Decision",
    "LibraryError",
    "MotionClass",
    "MotionLibrary",
    "PredictionOptionsError",
    "Predictor",
    "SampleWindow",
    "make_predictor",
    "predictor_class",
]
