"""The ``simulated-operator`` sensor's workcell options, and sessions built from a workcell.

One place turns the YAML options into :class:`OperatorParams`, so the source component
and ``reachflow simulate`` give the same session for the same workcell and seed. This
module imports no numpy: the host reads the schema when it loads plugins.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from reachflow.simulate.params import OperatorParams

if TYPE_CHECKING:
    from reachflow.simulate.session import Session
    from reachflow.workcell.model import Workcell

TYPE_NAME = "simulated-operator"
DEFAULT_REACHES = 60
DEFAULT_SEED = 0
DEFAULTS = OperatorParams()


def range_schema(
    description: str, default: tuple[float, float], minimum: float = 0
) -> dict[str, Any]:
    """JSON Schema of a ``[low, high]`` option (a range the simulator draws from)."""
    return {
        "type": "array",
        "items": {"type": "number", "minimum": minimum},
        "minItems": 2,
        "maxItems": 2,
        "default": list(default),
        "description": f"{description} [low, high]; default {list(default)}.",
    }


OPTIONS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "seed": {
            "type": "integer",
            "minimum": 0,
            "default": DEFAULT_SEED,
            "description": "Random seed: the same seed gives the same session.",
        },
        "reaches": {
            "type": "integer",
            "minimum": 1,
            "default": DEFAULT_REACHES,
            "description": "How many reaches between areas the operator makes; then the data ends.",
        },
        "sequence": {
            "oneOf": [
                {"enum": ["task", "random"]},
                {"type": "array", "items": {"type": "string"}, "minItems": 2},
            ],
            "default": "task",
            "description": (
                "Which areas the hand visits. task: neutral → critical → neutral … with some "
                "neutral↔neutral and critical↔critical moves; random: any other area each "
                "time; or a list of area names, repeated as needed (the first is where the "
                "hand starts)."
            ),
        },
        "rate_hz": {
            "oneOf": [
                {"type": "number", "exclusiveMinimum": 0},
                {
                    "type": "array",
                    "items": {"type": "number", "exclusiveMinimum": 0},
                    "minItems": 2,
                    "maxItems": 2,
                },
            ],
            "default": list(DEFAULTS.rate_hz),
            "description": (
                "Effective sample rate in Hz: a number (regular), or [low, high] for "
                "irregular intervals whose rate wanders between the bounds (a Kinect whose "
                "pose network drops frames); default [10, 30]."
            ),
        },
        "jitter_m": {
            "type": "number",
            "minimum": 0,
            "default": DEFAULTS.jitter_m,
            "description": "Position noise, standard deviation per axis in metres.",
        },
        "dropout": {
            "type": "object",
            "properties": {
                "fraction": {
                    "type": "number",
                    "minimum": 0,
                    "exclusiveMaximum": 1,
                    "default": DEFAULTS.dropout_fraction,
                    "description": "Share of the time the hand is lost (0 for never).",
                },
                "burst_s": range_schema(
                    "Duration of one run of lost samples, seconds", DEFAULTS.dropout_burst_s
                ),
            },
            "additionalProperties": False,
            "description": "Runs of samples without a hand (written as empty x,y,z).",
        },
        "outliers": {
            "type": "object",
            "properties": {
                "fraction": {
                    "type": "number",
                    "minimum": 0,
                    "maximum": 1,
                    "default": DEFAULTS.outlier_fraction,
                    "description": "Share of valid samples whose depth jumps to the background.",
                },
                "jump_m": range_schema(
                    "How far an outlier jumps along the sensor ray, metres", DEFAULTS.outlier_jump_m
                ),
                "into_areas": {
                    "type": "boolean",
                    "default": False,
                    "description": (
                        "Allow outliers to land inside key-areas (fake visits). Default false: "
                        "the areas the track visits are the ones the operator meant."
                    ),
                },
            },
            "additionalProperties": False,
            "description": "Depth outliers: the wrist pixel lands on background depth.",
        },
        "sensor_position": {
            "type": "array",
            "items": {"type": "number"},
            "minItems": 3,
            "maxItems": 3,
            "description": (
                "Sensor position [x, y, z] in the workcell frame, metres, for the direction of "
                "outlier jumps. Default: frame.sensor_position, else [0, 0, 1]."
            ),
        },
        "reach_s": range_schema(
            "Reach duration for 0.1 m and 0.9 m reaches, seconds", DEFAULTS.reach_s
        ),
        "dwell_s": range_schema("Time the hand stays in an area, seconds", DEFAULTS.dwell_s),
        "lift_m": range_schema("Lift of the hand between areas, metres", DEFAULTS.lift_m),
        "bow": range_schema("Sideways bow of a path as a share of its length", DEFAULTS.bow),
        "dwell_motion_m": {
            "type": "number",
            "minimum": 0,
            "default": DEFAULTS.dwell_motion_m,
            "description": "Amplitude of the hand's motion while it stays in an area, metres.",
        },
        "clearance_m": {
            "type": "number",
            "minimum": 0,
            "default": DEFAULTS.clearance_m,
            "description": "How far paths stay above and beside areas they pass, metres.",
        },
        "realtime": {
            "type": "boolean",
            "default": False,
            "description": (
                "Pace the operator to wall time (a live demo). Default false: as fast as the "
                "CPU allows, with the same events."
            ),
        },
    },
}


@dataclass(frozen=True)
class SimulationSettings:
    """Everything a session needs besides the areas."""

    params: OperatorParams
    reaches: int = DEFAULT_REACHES
    seed: int = DEFAULT_SEED
    sequence: str | list[str] = "task"
    realtime: bool = False


def settings_from_options(
    options: Mapping[str, Any], frame: Mapping[str, Any] | None = None
) -> SimulationSettings:
    """Options of a ``simulated-operator`` sensor (already schema-checked) → settings.

    :raises ValueError: a value the schema cannot check (a range whose low exceeds its
        high), with the option's name.
    """
    changes: dict[str, Any] = {}
    rate = options.get("rate_hz")
    if rate is not None:
        changes["rate_hz"] = (float(rate), float(rate)) if _is_number(rate) else _range(rate)
    for key in ("reach_s", "dwell_s", "lift_m", "bow"):
        if key in options:
            changes[key] = _range(options[key])
    for key in ("jitter_m", "dwell_motion_m", "clearance_m"):
        if key in options:
            changes[key] = float(options[key])
    dropout = options.get("dropout") or {}
    if "fraction" in dropout:
        changes["dropout_fraction"] = float(dropout["fraction"])
    if "burst_s" in dropout:
        changes["dropout_burst_s"] = _range(dropout["burst_s"])
    outliers = options.get("outliers") or {}
    if "fraction" in outliers:
        changes["outlier_fraction"] = float(outliers["fraction"])
    if "jump_m" in outliers:
        changes["outlier_jump_m"] = _range(outliers["jump_m"])
    if "into_areas" in outliers:
        changes["outliers_into_areas"] = bool(outliers["into_areas"])
    sensor = options.get("sensor_position") or (frame or {}).get("sensor_position")
    if sensor is not None:
        changes["sensor_position"] = tuple(float(v) for v in sensor)
    params = _with_names(DEFAULTS, changes)
    sequence = options.get("sequence", "task")
    return SimulationSettings(
        params=params,
        reaches=int(options.get("reaches", DEFAULT_REACHES)),
        seed=int(options.get("seed", DEFAULT_SEED)),
        sequence=sequence if isinstance(sequence, str) else [str(s) for s in sequence],
        realtime=bool(options.get("realtime", False)),
    )


def settings_for_workcell(workcell: Workcell) -> SimulationSettings:
    """The workcell's own operator when its sensor is a ``simulated-operator``, else defaults
    (with the sensor position taken from ``frame`` when there is one)."""
    options = workcell.sensor.options if workcell.sensor.type == TYPE_NAME else {}
    return settings_from_options(options, workcell.frame)


def simulate_for_workcell(
    workcell: Workcell,
    reaches: int | None = None,
    seed: int | None = None,
    params: OperatorParams | None = None,
) -> Session:
    """A session over the workcell's areas (``reachflow simulate``).

    Starts from the workcell's ``simulated-operator`` options when it has them; the
    arguments, when given, override them.

    :raises ComponentError: an option out of range or an unknown area in ``sequence``
        (one line, naming the option), which the CLI reports as a user mistake.
    """
    from reachflow.components import ComponentError
    from reachflow.simulate.session import simulate_session

    try:
        settings = settings_for_workcell(workcell)
        return simulate_session(
            workcell.areas,
            reaches if reaches is not None else settings.reaches,
            seed if seed is not None else settings.seed,
            params if params is not None else settings.params,
            settings.sequence,
        )
    except ValueError as exc:
        raise ComponentError(f"{workcell.sensor.yaml_path}: {exc}") from None


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _range(value: Any) -> tuple[float, float]:
    low, high = value
    return float(low), float(high)


#: YAML option → the OperatorParams field it sets, for messages that name the option.
OPTION_NAMES = {
    "dropout_fraction": "dropout.fraction",
    "dropout_burst_s": "dropout.burst_s",
    "outlier_fraction": "outliers.fraction",
    "outlier_jump_m": "outliers.jump_m",
    "outliers_into_areas": "outliers.into_areas",
}


def _with_names(base: OperatorParams, changes: dict[str, Any]) -> OperatorParams:
    """``replace`` whose ValueError names the YAML option rather than the dataclass field."""
    try:
        return replace(base, **changes)
    except ValueError as exc:
        message = str(exc)
        field, _, rest = message.partition(":")
        raise ValueError(f"{OPTION_NAMES.get(field, field)}:{rest}") from None
