"""Building the predictor a workcell asks for, with its library loaded from disk.

The method is looked up among the ``predictor`` types the host's plugins registered, the
built-in ``fused`` and ``thesis`` as any other, so a plugin can add a method.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from reachflow.prediction.base import Predictor
from reachflow.prediction.library import LibraryError, MotionLibrary
from reachflow.prediction.options import PredictionOptionsError
from reachflow.settings import SettingsError

if TYPE_CHECKING:
    from reachflow.geometry import Area
    from reachflow.host import PluginHost
    from reachflow.workcell.model import PredictionConfig

PREDICTOR_KIND = "predictor"


def predictor_class(host: PluginHost, method: str) -> type[Predictor]:
    """The registered predictor type named ``method``.

    :raises PredictionOptionsError: no installed plugin provides it.
    """
    cls = host.component_type(PREDICTOR_KIND, method)
    if cls is None or not issubclass(cls, Predictor):
        known = ", ".join(host.type_names(PREDICTOR_KIND)) or "none installed"
        raise PredictionOptionsError(
            f"prediction.method: unknown method {method!r}; use one of {known}"
        )
    return cls


def make_predictor(
    host: PluginHost, config: PredictionConfig, areas: Mapping[str, Area], *, seed: int = 0
) -> Predictor:
    """The configured method, with ``config.library`` loaded when that file exists.

    :raises PredictionOptionsError: unknown method or bad ``prediction.options``.
    :raises LibraryError: the library file exists but is unusable (corrupt, not ours,
        learnt for other areas or by the other method).
    """
    cls = predictor_class(host, config.method)
    try:
        settings = cls.Settings.from_options(config.options)
    except SettingsError as exc:
        raise PredictionOptionsError(exc.describe(("prediction", "options"))) from None
    library = MotionLibrary(config.method, areas)
    if config.library is not None and config.library.exists():
        library = MotionLibrary.load(config.library, areas, method=config.method)
        dims = cls.feature_dims
        if dims is not None and any(c.mixture.dims != dims for c in library):
            raise LibraryError(
                f"{config.library}: motion library holds models of the wrong dimension for "
                f"method {config.method!r}; delete the file to relearn"
            )
    return cls(library, areas, settings, seed=seed, learning=config.learn == "online")
