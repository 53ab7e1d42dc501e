"""Motion library and prediction methods.

``make_predictor`` builds the method a workcell's ``prediction:`` block asks for:
``fused`` (the default) or ``thesis`` (the thesis as written, the reference).
"""

from __future__ import annotations

from reachflow.prediction.base import Decision, Predictor, SampleWindow
from reachflow.prediction.factory import make_predictor, predictor_class
from reachflow.prediction.library import LibraryError, MotionClass, MotionLibrary
from reachflow.prediction.options import PredictionOptionsError, options_schema, resolve_options

__all__ = [
    "Decision",
    "LibraryError",
    "MotionClass",
    "MotionLibrary",
    "PredictionOptionsError",
    "Predictor",
    "SampleWindow",
    "make_predictor",
    "options_schema",
    "predictor_class",
    "resolve_options",
]
