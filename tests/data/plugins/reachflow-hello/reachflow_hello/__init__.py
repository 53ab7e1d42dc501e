"""A third-party reachflow plugin written only against the public plugin API.

- sensor ``hello-wave``: hand positions moving back and forth between two points
  (no hardware, no files), on a simulated clock;
- output ``hello-counter``: counts the run's events by type and, at the end of the run,
  writes the counts as JSON to ``path`` (relative to the workcell folder).

The sensor keeps to the escape hatch (a raw JSON Schema, options as a dict in
``self.options``) so that the suite tests it; the output declares ``Settings``, as a new
plugin should.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections import Counter
from collections.abc import Iterator
from typing import Any

from reachflow import hookimpl
from reachflow.api import Component, Output, Settings, Source, option

__version__ = "0.3.0"


class HelloWave(Source):
    type_name = "hello-wave"
    description = "Waves the hand between two points (test data)."
    options_schema = {
        "type": "object",
        "properties": {
            "start": {"type": "array", "items": {"type": "number"}, "minItems": 3,
                      "maxItems": 3, "default": [0.3, 0.0, 0.8],
                      "description": "One end of the wave (metres, workcell frame)."},
            "end": {"type": "array", "items": {"type": "number"}, "minItems": 3,
                    "maxItems": 3, "default": [0.7, -0.35, 0.8],
                    "description": "The other end."},
            "waves": {"type": "integer", "minimum": 1, "default": 3,
                      "description": "How many times to go there and back."},
            "rate_hz": {"type": "number", "exclusiveMinimum": 0, "default": 30,
                        "description": "Samples per second."},
        },
    }

    def make_clock(self):
        from reachflow.api import SimulatedClock

        return SimulatedClock()

    def samples(self) -> Iterator[Any]:
        from reachflow.api import HandSample

        start = self.options.get("start", [0.3, 0.0, 0.8])
        end = self.options.get("end", [0.7, -0.35, 0.8])
        rate = float(self.options.get("rate_hz", 30))
        period_s = 4.0  # dwell, go, dwell, come back
        count = int(self.options.get("waves", 3) * period_s * rate)
        for i in range(count):
            t = i / rate
            phase = (t % period_s) / period_s
            # 0..0.25 dwell at start, 0.25..0.5 go, 0.5..0.75 dwell at end, 0.75..1 return
            if phase < 0.25:
                s = 0.0
            elif phase < 0.5:
                s = 0.5 - 0.5 * math.cos(math.pi * (phase - 0.25) / 0.25)
            elif phase < 0.75:
                s = 1.0
            else:
                s = 0.5 + 0.5 * math.cos(math.pi * (phase - 0.75) / 0.25)
            position = tuple(a + s * (b - a) for a, b in zip(start, end, strict=True))
            yield HandSample(t, position)


class HelloCounter(Output):
    type_name = "hello-counter"
    description = "Counts events by type (test data)."

    class Settings(Settings):
        path: str | None = option(
            None, min_length=1, description="Where to write the counts (JSON) when the run ends."
        )

    def __init__(self, options, context) -> None:
        super().__init__(options, context)
        self.counts: Counter[str] = Counter()

    @hookimpl
    def reachflow_event(self, event) -> None:
        self.counts[event["type"]] += 1

    @hookimpl
    def reachflow_run_end(self, summary) -> None:
        path = self.settings.path
        if path is None:
            return
        target = self.context.resolve(path)
        fd, temp = tempfile.mkstemp(dir=target.parent, prefix=target.name, suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as file:
            json.dump(dict(self.counts), file)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temp, target)


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    return [HelloWave, HelloCounter]
