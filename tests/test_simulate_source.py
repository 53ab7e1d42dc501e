"""The ``simulated-operator`` sensor component and ``simulate_for_workcell``."""

from __future__ import annotations

import subprocess
import sys

import jsonschema
import numpy as np
import pytest

from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, ComponentError, Source
from reachflow.geometry import Area
from reachflow.samples import HandSample
from reachflow.simulate import OperatorParams, simulate_for_workcell, simulate_session
from reachflow.simulate.options import SimulatedOperatorSettings
from reachflow.simulate.params import Dropout, Outliers
from reachflow.simulate.source import SimulatedOperatorSource
from reachflow.workcell.model import ComponentConfig, Workcell

AREAS = {
    "N": Area("N", (0.30, 0.00, 0.80), 0.08, 0.10),
    "Right": Area("Right", (0.814, -0.445, 0.80), 0.08, 0.10, critical=True),
    "Left": Area("Left", (0.814, 0.445, 0.80), 0.08, 0.10, critical=True),
}
VALIDATOR = jsonschema.Draft202012Validator(SimulatedOperatorSource.options_schema)


def workcell(options=None, sensor_type="simulated-operator", frame=None) -> Workcell:
    config = ComponentConfig(sensor_type, dict(options or {}), "sensor")
    return Workcell(path=None, name="test", sensor=config, areas=dict(AREAS), frame=frame)


def source(options=None, **kwargs) -> SimulatedOperatorSource:
    wc = workcell(options, **kwargs)
    context = ComponentContext(wc, SimulatedClock(), lambda *a, **k: {}, "sensor")
    return SimulatedOperatorSource(wc.sensor.options, context)


def test_the_component_declares_its_type_kind_and_a_valid_schema():
    assert issubclass(SimulatedOperatorSource, Source)
    assert SimulatedOperatorSource.type_name == "simulated-operator"
    assert SimulatedOperatorSource.kind == "sensor"
    assert SimulatedOperatorSource.produces == "positions"
    jsonschema.Draft202012Validator.check_schema(SimulatedOperatorSource.options_schema)
    for name, prop in SimulatedOperatorSource.options_schema["properties"].items():
        assert prop.get("description"), name


@pytest.mark.parametrize(
    "options",
    [
        {},
        {"seed": 3, "reaches": 80},
        {"rate_hz": 15, "jitter_m": 0.01, "sequence": "random"},
        {"rate_hz": [12, 28], "sequence": ["N", "Right", "N", "Left"]},
        {"dropout": {"fraction": 0.1, "burst_s": [0.1, 0.4]}, "outliers": {"fraction": 0}},
        {"sensor_position": [0, 0, 1.2], "realtime": True, "lift_m": [0.05, 0.15]},
    ],
)
def test_schema_accepts_valid_options(options):
    assert list(VALIDATOR.iter_errors(options)) == []


@pytest.mark.parametrize(
    "options",
    [
        {"reaches": 0},
        {"jitter_m": -0.01},
        {"rate_hz": [10]},
        {"rate_hz": 0},
        {"sequence": "sometimes"},
        {"dropout": {"fraction": 1.0}},
        {"dropout": {"fractoin": 0.1}},
        {"outliers": {"jump_m": [0.2, 1.0, 2.0]}},
        {"sensor_position": [0, 0]},
    ],
)
def test_schema_refuses_invalid_options(options):
    assert list(VALIDATOR.iter_errors(options)) != []


def test_samples_are_the_session_as_hand_samples_on_a_simulated_clock():
    options = {"seed": 4, "reaches": 6, "dropout": {"fraction": 0.2}}
    src = source(options)
    assert isinstance(src.make_clock(), SimulatedClock)
    src.open()
    samples = list(src.samples())
    expected = simulate_session(AREAS, 6, 4, OperatorParams(dropout=Dropout(fraction=0.2)))
    assert len(samples) == len(expected.times)
    assert all(isinstance(s, HandSample) for s in samples)
    assert [s.t for s in samples] == expected.times.tolist()
    lost = [s for s in samples if s.position is None]
    assert len(lost) == int(expected.lost.sum()) > 0
    assert all(s.confidence == 0.0 for s in lost)
    valid = [s for s in samples if s.position is not None]
    assert np.array_equal(np.array([s.position for s in valid]), expected.positions[~expected.lost])
    assert all(isinstance(v, float) for v in valid[0].position)
    src.close()


def test_realtime_paces_the_clock_to_wall_time():
    assert source({"realtime": True}).make_clock()._pace == 1.0
    assert source({}).make_clock()._pace is None


def test_sensor_position_defaults_to_the_workcell_frame():
    frame = {"sensor_position": [0.1, 0.2, 1.3], "sensor_rpy_deg": [0, 6, 0]}

    def settings(options, frame=None):  # type: ignore[no-untyped-def]
        return SimulatedOperatorSettings.from_options(options).in_frame(frame)

    assert settings({}, frame).sensor_xyz == (0.1, 0.2, 1.3)
    assert settings({"sensor_position": [0, 0, 2]}, frame).sensor_xyz == (0.0, 0.0, 2.0)
    assert settings({}).sensor_xyz == (0.0, 0.0, 1.0)


def test_options_are_the_operator_params():
    p = SimulatedOperatorSettings.from_options(
        {
            "seed": 7,
            "reaches": 9,
            "rate_hz": 20,
            "jitter_m": 0.02,
            "dropout": {"fraction": 0.1, "burst_s": [0.2, 0.3]},
            "outliers": {"fraction": 0.05, "jump_m": [0.3, 0.6], "into_areas": True},
            "sequence": ["N", "Left"],
        }
    )
    assert isinstance(p, OperatorParams)
    assert (p.seed, p.reaches, p.sequence) == (7, 9, ("N", "Left"))
    assert p.rate_range == (20.0, 20.0) and p.jitter_m == 0.02
    assert p.dropout == Dropout(fraction=0.1, burst_s=(0.2, 0.3))
    assert p.outliers == Outliers(fraction=0.05, jump_m=(0.3, 0.6), into_areas=True)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"rate_hz": [30, 10]}, r"rate_hz: \[30.0, 10.0\] must be \[low, high\]"),
        ({"dropout": {"burst_s": [0.5, 0.1]}}, r"dropout\.burst_s: "),
    ],
)
def test_what_the_schema_cannot_check_fails_with_one_line(options, message):
    with pytest.raises(ComponentError, match=message) as info:
        source(options)
    assert "\n" not in str(info.value)


def test_an_unknown_area_in_the_sequence_fails_at_open_with_one_line():
    src = source({"sequence": ["N", "Rihgt"]})
    with pytest.raises(ComponentError, match="unknown area 'Rihgt'; areas are N, Right, Left"):
        src.open()


def test_simulate_for_workcell_gives_what_the_source_gives():
    options = {"seed": 11, "reaches": 5, "jitter_m": 0.01}
    src = source(options)
    src.open()
    from_source = src.session
    session = simulate_for_workcell(workcell(options))
    assert np.array_equal(session.positions, from_source.positions, equal_nan=True)
    # Arguments override the workcell's options.
    other = simulate_for_workcell(workcell(options), reaches=3, seed=12)
    assert len(other.reaches) == 3
    assert other.truth != session.truth[: len(other.truth)]


def test_simulate_for_workcell_reports_bad_options_as_a_user_mistake():
    with pytest.raises(ComponentError, match=r"^sensor: sequence\[1\]: unknown area 'Rigth'"):
        simulate_for_workcell(workcell({"sequence": ["N", "Rigth"]}))


def test_simulate_for_workcell_works_for_any_sensor_type():
    replay = workcell({"positions": "s.csv"}, sensor_type="replay")
    session = simulate_for_workcell(replay, reaches=4, seed=1)
    assert len(session.reaches) == 4
    assert {v.area for v in session.truth} <= set(AREAS)


def test_importing_the_component_does_not_import_numpy():
    code = "import sys, reachflow.simulate.source; print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
