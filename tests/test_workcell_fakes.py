"""Small component types and helpers shared by the workcell tests (no tests here).

The built-in types are written concurrently elsewhere, so the workcell tests register
these stand-ins on a bare PluginHost instead of depending on them.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from reachflow import hookimpl
from reachflow.components import Component, Output, Robot, Source, Task
from reachflow.host import PluginHost, PluginInfo

DATA = Path(__file__).parent / "data" / "workcells"


class FakeReplay(Source):
    type_name = "replay"
    description = "Replays hand positions from a CSV file."
    options_schema = {
        "type": "object",
        "properties": {
            "positions": {"type": "string", "description": "CSV file of hand positions."},
            "realtime": {"type": "boolean", "description": "Replay at the file's pace."},
        },
        "required": ["positions"],
    }


class FakeSimulatedOperator(Source):
    type_name = "simulated-operator"
    options_schema = {
        "type": "object",
        "properties": {
            "seed": {"type": "integer", "description": "Random seed."},
            "reaches": {"type": "integer", "minimum": 1, "description": "Reaches to make."},
        },
    }


class FakePose(Component):
    type_name = "fake-pose"
    kind = "pose_model"
    options_schema = {
        "type": "object",
        "properties": {
            "keypoint": {
                "enum": ["right_wrist", "left_wrist"],
                "description": "Keypoint to track.",
            }
        },
    }


class FakeArm(Robot):
    type_name = "fake-arm"
    options_schema = {
        "type": "object",
        "properties": {
            "speed": {
                "type": "number",
                "exclusiveMinimum": 0,
                "maximum": 1,
                "description": "Fraction of full speed.",
            }
        },
    }


class SevenAxisArm(Robot):
    type_name = "seven-axis"
    joint_count = 7


class FakeCycle(Task):
    type_name = "cycle"
    options_schema = {
        "type": "object",
        "properties": {
            "motions": {
                "type": "array",
                "items": {"type": "string"},
                "description": "Motions to play, in order.",
            }
        },
    }


class FakeEventLog(Output):
    type_name = "event-log"
    options_schema = {
        "type": "object",
        "properties": {
            "path": {"type": "string", "description": "JSON-lines file to write."},
            "hands": {"type": "boolean", "description": "Also log every hand sample."},
        },
        "required": ["path"],
    }


FAKE_TYPES: list[type[Component]] = [
    FakeReplay,
    FakeSimulatedOperator,
    FakePose,
    FakeArm,
    SevenAxisArm,
    FakeCycle,
    FakeEventLog,
]


class FakePlugin:
    """A plugin object, registered exactly as an entry point's module would be."""

    def __init__(self, types: list[type[Component]]) -> None:
        self.types = types

    @hookimpl
    def reachflow_component_types(self) -> list[type[Component]]:
        return list(self.types)


def make_host(*extra: type[Component]) -> PluginHost:
    """A host with the fake types (plus ``extra``) and no entry points loaded; its
    prediction methods are the real ones, since every workcell names one (``fused`` by
    default)."""
    from reachflow.prediction.fused import FusedPredictor
    from reachflow.prediction.thesis import ThesisPredictor

    host = PluginHost()
    host.register(FakePlugin([*FAKE_TYPES, FusedPredictor, ThesisPredictor, *extra]), name="fakes")
    return host


def add_failed_plugin(host: PluginHost, name: str, distribution: str, error: str) -> None:
    """Record a plugin that failed to import, as PluginHost.load does for a broken one."""
    host.plugins[name] = PluginInfo(name=name, distribution=distribution, version="1.0",
                                    error=error)


def write(folder: Path, text: str, name: str = "wc.yaml") -> Path:
    """Write a dedented workcell file; the first line of ``text`` after the opening
    newline is line 1 of the file."""
    path = folder / name
    path.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
    return path


MINIMAL = """
reachflow: 1
sensor: {type: replay, positions: session.csv}
areas:
  N: {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
"""
