"""The ``simulated-operator`` sensor's workcell options, and sessions built from a workcell.

One declaration (:class:`SimulatedOperatorSettings`, built on the shared
:class:`~reachflow.simulate.params.OperatorParams`) is what the source component reads
and what ``reachflow simulate`` reads, so both give the same session for the same
workcell and seed. This module imports no numpy: the host reads the schema when it loads
plugins.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from reachflow.settings import option
from reachflow.simulate.params import OperatorParams

if TYPE_CHECKING:
    from reachflow.simulate.session import Session
    from reachflow.workcell.model import Workcell

TYPE_NAME = "simulated-operator"


class SimulatedSensorSettings(OperatorParams):
    """What every simulated operator takes besides its knobs (``pybullet-operator`` too)."""

    seed: int = option(
        0, minimum=0, description="Random seed: the same seed gives the same session."
    )
    realtime: bool = option(
        False,
        description="Pace the operator to wall time (a live demo). Default false: as fast "
        "as the CPU allows, with the same events.",
    )


class SimulatedOperatorSettings(SimulatedSensorSettings):
    """The options of a ``simulated-operator`` sensor."""

    reaches: int = option(
        60,
        minimum=1,
        description="How many reaches between areas the operator makes; then the data ends.",
    )
    sequence: Literal["task", "random"] | tuple[str, ...] = option(
        "task",
        min_items=2,
        description="Which areas the hand visits. task: neutral → critical → neutral …, with "
        "20 % of departures from a neutral area to another neutral area and 25 % from a "
        "critical area to another critical area, the less-made moves preferred; random: "
        "any other area each time; or a list of area names, repeated as needed "
        "([N, Right, N, Left]; the first is where the hand starts).",
    )


def settings_for_workcell(workcell: Workcell) -> SimulatedOperatorSettings:
    """The workcell's own operator when its sensor is a ``simulated-operator``, else the
    defaults; the sensor where the workcell's ``frame`` puts it unless the options say.

    :raises reachflow.settings.SettingsError: options the declaration refuses.
    """
    options = workcell.sensor.options if workcell.sensor.type == TYPE_NAME else {}
    return SimulatedOperatorSettings.from_options(options).in_frame(workcell.frame)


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
            params if params is not None else settings,
            settings.sequence,
        )
    except ValueError as exc:  # SettingsError too
        raise ComponentError(f"{workcell.sensor.yaml_path}: {exc}") from None

