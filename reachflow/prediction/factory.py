"""Building the predictor a workcell asks for, with its library loaded from disk."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from reachflow.prediction.base import Predictor
from reachflow.prediction.library import LibraryError, MotionLibrary
from reachflow.prediction.options import option_specs, resolve_options

if TYPE_CHECKING:
    from reachflow.geometry import Area
    from reachflow.workcell.model import PredictionConfig


def predictor_class(method: str) -> type[Predictor]:
    """The Predictor subclass implementing ``method`` ("fused" or "thesis")."""
    option_specs(method)  # raises PredictionOptionsError for an unknown method
    if method == "thesis":
        from reachflow.prediction.thesis import ThesisPredictor

        return ThesisPredictor
    from reachflow.prediction.fused import FusedPredictor

    return FusedPredictor


def make_predictor(
    config: PredictionConfig, areas: Mapping[str, Area], *, seed: int = 0
) -> Predictor:
    """The configured method, with ``config.library`` loaded when that file exists.

    :raises PredictionOptionsError: unknown method or bad ``prediction.options``.
    :raises LibraryError: the library file exists but is unusable (corrupt, not ours,
        learnt for other areas or by the other method).
    """
    cls = predictor_class(config.method)
    options = resolve_options(config.method, config.options)
    library = MotionLibrary(config.method, areas)
    if config.library is not None and config.library.exists():
        library = MotionLibrary.load(config.library, areas, method=config.method)
        dims = getattr(cls, "feature_dims", None)
        if dims is not None and any(c.mixture.dims != dims for c in library):
            raise LibraryError(
                f"{config.library}: motion library holds models of the wrong dimension for "
                f"method {config.method!r}; delete the file to relearn"
            )
    return cls(library, areas, options, seed=seed, learning=config.learn == "online")
