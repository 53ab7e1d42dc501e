"""Tuning knobs of each prediction method (``prediction.options`` in the workcell).

Every option has a default, a type, a range and a one-line meaning; docs/prediction.md
lists the same table. Unknown or out-of-range options are a user mistake and get a
one-line message naming the key and the fix.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


class PredictionOptionsError(ValueError):
    """A ``prediction.options`` value is unknown or out of range."""


@dataclass(frozen=True)
class OptionSpec:
    name: str
    default: Any
    kind: type
    """int, float or bool."""
    minimum: float | None
    maximum: float | None
    doc: str


def _spec(name: str, default: Any, lo: float | None, hi: float | None, doc: str) -> OptionSpec:
    return OptionSpec(name, default, type(default), lo, hi, doc)


_RTG_SPECS = (
    _spec("trajectories", 20, 1, 500, "RTG trajectories generated per demonstration."),
    _spec("components", 5, 1, 50, "Gaussian components per motion class."),
)

METHOD_OPTIONS: dict[str, tuple[OptionSpec, ...]] = {
    "thesis": (
        *_RTG_SPECS,
        _spec("delta", 0.5, 0.0, None, "RTG bound Δ on DTW(X, X+δX), metres summed over the path."),
    ),
    "fused": (
        _spec("trajectories", 20, 1, 500,
              "RTG trajectories per (re)fit, shared among the kept reaches."),
        _spec("components", 6, 1, 50, "Gaussian components per motion class."),
        _spec("resample_points", 24, 4, 200,
              "Demonstrations are resampled to this many points, evenly in time."),
        _spec("delta", 0.6, 0.0, None,
              "RTG bound Δ on DTW(X, X+δX) over the resampled path, metres summed."),
        _spec("jitter_m", 0.04, 0.0, 0.5,
              "Sensor jitter std; its square is added to every mixture covariance."),
        _spec("height_scale", 1.0, 0.0, 10.0,
              "Height is scaled by this in the mixtures (lift varies between reaches)."),
        _spec("anchor_start", 1.0, 0.0, 1.0,
              "Move each class's path to start where this reach started (1) or not (0)."),
        _spec("history", 5, 1, 50, "Latest reaches of a class kept and refitted (adaptation)."),
        _spec("adapt", True, None, None, "Refit a known class with later completed reaches."),
        _spec("adapt_every", 10, 1, 1000,
              "Once a class has `history` reaches, refit it every this many reaches "
              "(1: every reach)."),
        _spec("gmm_weight", 0.5, 0.0, None, "Weight of the mixture log-likelihood evidence."),
        _spec("gmm_cap", 4.0, 0.0, None,
              "Largest per-sample log-likelihood deficit one sample can add (outliers)."),
        _spec("shape_weight", 0.2, 0.0, None,
              "Weight of the evidence from the reach shape pooled over all classes "
              "(progress, lateral offset and height relative to start and target)."),
        _spec("heading_weight", 2.0, 0.0, None,
              "Weight κ of the heading evidence κ·(cos θ - 1)."),
        _spec("heading_arc", True, None, None,
              "Heading expects the hand on an arc from the reach's start to the area."),
        _spec("heading_anchor", 0.0, 0.0, 1.0,
              "Without heading_arc: the velocity is compared with the direction to each area "
              "from the reach's start (0), the hand (1), or a point between."),
        _spec("heading_window_s", 0.15, 0.02, 2.0, "Span of the velocity estimate, seconds."),
        _spec("min_speed_mps", 0.15, 0.0, None, "No heading evidence below this hand speed."),
        _spec("half_life_s", 0.3, 0.01, 10.0, "Evidence forgetting: half-life in seconds."),
        _spec("evidence_step_m", 0.02, 0.0, None,
              "Evidence per sample is scaled by the distance the hand moved over this; "
              "0: scaled by time instead (see reference_rate_hz)."),
        _spec("reference_rate_hz", 30.0, 1.0, 1000.0,
              "With evidence_step_m 0: evidence per sample is scaled by dt·rate (per time)."),
        _spec("outlier_m", 0.10, 0.0, None,
              "A sample this far from the constant-velocity guess is an outlier and ignored."),
        _spec("margin", 0.9, 0.5, 1.0, "Name an area when its probability reaches this."),
        _spec("release", 0.6, 0.0, 1.0,
              "Withdraw a named area when its probability falls below this."),
        _spec("depart_m", 0.04, 0.0, 0.5,
              "A reach starts when the hand has moved this far from where it rested in the "
              "origin, before it leaves the area, and may be predicted from then on; "
              "0: a reach starts when the hand leaves the area (the thesis)."),
        _spec("novel_targets", False, None, None,
              "Also consider areas with no learnt class from the origin (heading evidence "
              "plus a flat mixture likelihood)."),
        _spec("novel_log_density", -2.0, None, None,
              "Per-sample log density of the 'unlearnt motion' hypothesis."),
    ),
}


def option_specs(method: str) -> tuple[OptionSpec, ...]:
    try:
        return METHOD_OPTIONS[method]
    except KeyError:
        known = ", ".join(sorted(METHOD_OPTIONS))
        raise PredictionOptionsError(
            f"prediction.method: unknown method {method!r}; use one of {known}"
        ) from None


def resolve_options(method: str, options: Mapping[str, Any] | None) -> dict[str, Any]:
    """Defaults of ``method`` overridden by ``options``, checked; raises PredictionOptionsError."""
    specs = {s.name: s for s in option_specs(method)}
    resolved = {name: spec.default for name, spec in specs.items()}
    for key, value in (options or {}).items():
        spec = specs.get(key)
        if spec is None:
            close = difflib.get_close_matches(str(key), specs, n=1)
            hint = f"did you mean {close[0]!r}?" if close else f"known: {', '.join(specs)}"
            raise PredictionOptionsError(
                f"prediction.options.{key}: unknown option for method {method!r}; {hint}"
            )
        resolved[key] = _checked(spec, value)
    if method == "fused" and resolved["release"] > resolved["margin"]:
        raise PredictionOptionsError(
            "prediction.options.release: must not exceed margin "
            f"({resolved['release']} > {resolved['margin']}); lower release or raise margin"
        )
    return resolved


def _checked(spec: OptionSpec, value: Any) -> Any:
    where = f"prediction.options.{spec.name}"
    if spec.kind is bool:
        if not isinstance(value, bool):
            raise PredictionOptionsError(f"{where}: must be true or false (got {value!r})")
        return value
    numeric = isinstance(value, int | float) and not isinstance(value, bool)
    if not numeric or (spec.kind is int and not float(value).is_integer()):
        kind = "an integer" if spec.kind is int else "a number"
        raise PredictionOptionsError(f"{where}: must be {kind} (got {value!r})")
    value = spec.kind(value)
    if (spec.minimum is not None and value < spec.minimum) or (
        spec.maximum is not None and value > spec.maximum
    ):
        lo = "-inf" if spec.minimum is None else spec.minimum
        hi = "inf" if spec.maximum is None else spec.maximum
        raise PredictionOptionsError(f"{where}: must be within [{lo}, {hi}] (got {value})")
    return value


def options_schema(method: str) -> dict[str, Any]:
    """A JSON Schema fragment for ``prediction.options`` of ``method`` (for editors)."""
    props: dict[str, Any] = {}
    for spec in option_specs(method):
        kind = {bool: "boolean", int: "integer", float: "number"}[spec.kind]
        prop: dict[str, Any] = {"type": kind, "default": spec.default, "description": spec.doc}
        if spec.minimum is not None:
            prop["minimum"] = spec.minimum
        if spec.maximum is not None:
            prop["maximum"] = spec.maximum
        props[spec.name] = prop
    return {"type": "object", "properties": props, "additionalProperties": False}
