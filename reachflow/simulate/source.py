"""The ``simulated-operator`` sensor: a workcell that runs with no hardware and no CSV.

It simulates the whole session when opened (a few milliseconds per reach) and then yields
its samples on a simulated clock, exactly the samples ``reachflow simulate`` would write
for the same workcell, so a run on this source and a replay of that CSV agree.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING

from reachflow.components import ComponentError, Source
from reachflow.samples import HandSample
from reachflow.simulate.options import TYPE_NAME, SimulatedOperatorSettings

if TYPE_CHECKING:
    from reachflow.clock import Clock
    from reachflow.simulate.session import Session


class SimulatedOperatorSource(Source):
    """Hand positions of a simulated operator reaching between the workcell's areas."""

    type_name = TYPE_NAME
    kind = "sensor"
    produces = "positions"
    description = (
        "A simulated operator reaching between the workcell's areas, seen through a "
        "Kinect-like sensor (irregular rate, jitter, dropouts, depth outliers)."
    )
    Settings = SimulatedOperatorSettings
    settings: SimulatedOperatorSettings

    session: Session | None = None
    """The simulated session, once opened (the truth is there, for tests and tools)."""

    def make_clock(self) -> Clock:
        from reachflow.clock import SimulatedClock

        return SimulatedClock(pace=1.0 if self.settings.realtime else None)

    def open(self) -> None:
        from reachflow.simulate.session import simulate_session

        workcell = self.context.workcell
        try:
            settings = self.settings.in_frame(workcell.frame)
            self.session = simulate_session(
                workcell.areas, settings.reaches, settings.seed, settings, settings.sequence
            )
        except ValueError as exc:
            raise ComponentError(
                f"{exc} (a simulated-operator option; see docs/evaluation.md)"
            ) from None

    def samples(self) -> Iterator[HandSample]:
        if self.session is None:
            raise ComponentError("the simulated operator was not opened")
        for t, position in self.session.rows():
            yield HandSample(t, position, 1.0 if position is not None else 0.0)

    def span(self) -> tuple[float, float] | None:
        times = self.session.times if self.session is not None else ()
        return (float(times[0]), float(times[-1])) if len(times) else None

    def close(self) -> None:
        self.session = None
