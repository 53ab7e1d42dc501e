"""A plugin adds a prediction method: a ``predictor`` type, registered like any other type.

The built-in ``fused`` and ``thesis`` go through the same hook, so a method from another
distribution is validated (its ``prediction.options`` against its ``Settings``, with
located errors) and run exactly as they are.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

from reachflow import hookimpl
from reachflow.components import Component
from reachflow.host import PluginHost, load_host
from reachflow.prediction import Decision, PredictionOptionsError, Predictor, make_predictor
from reachflow.prediction.base import UNDECIDED, SampleWindow
from reachflow.run import Run
from reachflow.settings import Settings, option
from reachflow.workcell import load_workcell, validate_file
from reachflow.workcell.model import PredictionConfig


class NearestArea(Predictor):
    """Names the area nearest the hand once it is within ``radius_m`` of it; learns nothing."""

    type_name = "nearest"
    description = "The area nearest the hand (test data)."

    class Settings(Settings):
        radius_m: float = option(
            0.25, exclusive_minimum=0, description="Name an area closer than this, metres."
        )

    settings: Settings

    def begin_reach(self, origin: str | None, t: float, position: np.ndarray) -> None:
        self.origin = origin

    def update(self, t: float, position: np.ndarray, window: SampleWindow) -> Decision:
        distances = {
            name: float(np.linalg.norm(np.asarray(area.center[:2]) - position[:2]))
            for name, area in self.areas.items()
            if name != self.origin
        }
        name = min(distances, key=distances.__getitem__)
        if distances[name] > self.settings.radius_m:
            return UNDECIDED
        return Decision(name, {name: 1.0})

    def end_reach(self) -> None:
        self.origin = None

    def learn(self, origin: str, target: str, times: np.ndarray, positions: np.ndarray) -> bool:
        return False


class MethodPlugin:
    @hookimpl
    def reachflow_component_types(self) -> list[type[Component]]:
        return [NearestArea]


WORKCELL = """\
reachflow: 1
sensor: {type: simulated-operator, seed: 2, reaches: 6}
areas:
  N: {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  A: {center: [0.70, -0.35, 0.80], radius: 0.08, height: 0.10, critical: true}
  B: {center: [0.70, 0.35, 0.80], radius: 0.08, height: 0.10}
prediction:
  method: nearest
  options: {radius_m: 0.2}
"""


@pytest.fixture
def host() -> PluginHost:
    host = load_host(autoload=False)
    host.register(MethodPlugin(), name="nearest-method")
    return host


def test_a_plugins_method_validates_and_runs(tmp_path: Path, host: PluginHost) -> None:
    path = tmp_path / "wc.yaml"
    path.write_text(WORKCELL)
    assert validate_file(path, host) == []
    workcell = load_workcell(path, host)
    summary = Run(workcell, host).execute()
    assert summary["method"] == "nearest"
    assert summary["predictions"] > 0


def test_its_options_get_located_errors_like_any_other(tmp_path: Path, host: PluginHost) -> None:
    path = tmp_path / "wc.yaml"
    path.write_text(WORKCELL.replace("{radius_m: 0.2}", "{radius: 0.2}"))
    [error] = [d.format() for d in validate_file(path, host)]
    assert error.startswith(f"{path}:9:13: prediction.options.radius: unknown key 'radius'; "
                            "did you mean 'radius_m'?"), error
    path.write_text(WORKCELL.replace("{radius_m: 0.2}", "{radius_m: 0}"))
    [error] = [d.format() for d in validate_file(path, host)]
    assert error.startswith(f"{path}:9:23: prediction.options.radius_m: 0 is too small"), error


def test_a_method_nobody_installed_is_an_unknown_predictor_type(tmp_path: Path) -> None:
    path = tmp_path / "wc.yaml"
    path.write_text(WORKCELL)
    [error] = [d.format() for d in validate_file(path, load_host(autoload=False))]
    assert error.startswith(f"{path}:8:11: prediction.method: unknown predictor type "
                            "'nearest'"), error
    assert "installed: fused, thesis" in error


def test_make_predictor_finds_the_method_through_the_host(host: PluginHost) -> None:
    areas: Mapping = {}
    predictor = make_predictor(host, PredictionConfig(method="nearest"), areas)
    assert isinstance(predictor, NearestArea) and predictor.settings.radius_m == 0.25
    with pytest.raises(PredictionOptionsError, match="unknown method 'nearest'"):
        make_predictor(load_host(autoload=False), PredictionConfig(method="nearest"), areas)


def test_the_editor_schema_checks_the_options_of_the_method_written(host: PluginHost) -> None:
    import jsonschema

    from reachflow.workcell import composed_schema

    validator = jsonschema.Draft202012Validator(composed_schema(host))
    base = {"reachflow": 1, "sensor": {"type": "simulated-operator"},
            "areas": {"N": {"center": [0, 0, 0], "radius": 0.1, "height": 0.1}}}

    def valid(prediction: dict) -> bool:
        return validator.is_valid({**base, "prediction": prediction})

    assert valid({"options": {"margin": 0.8}})  # no method: fused's options
    assert valid({"method": "nearest", "options": {"radius_m": 0.1}})
    assert not valid({"method": "nearest", "options": {"margin": 0.8}})
    assert not valid({"method": "thesis", "options": {"margin": 0.8}})
    assert not valid({"method": "magic"})
