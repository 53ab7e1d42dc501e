"""Options: defaults, ID widths, codes, layouts; located errors from ``validate``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from can_testing import bench_workcell
from reachflow_can.options import CanSettings, signal_codes

from reachflow.components import ComponentError
from reachflow.host import load_host
from reachflow.settings import SettingsError
from reachflow.workcell import validate_file


def parse(**options: Any) -> CanSettings:
    return CanSettings.from_options({"channel": "can0", **options})


def test_defaults(tmp_path: Path) -> None:
    settings = parse()
    assert settings.interface == "socketcan"
    assert (settings.event_id, settings.state_id, settings.extended_id) == (0x6A0, 0x6A1, False)
    assert (settings.repeat, settings.period_s, settings.reconnect_s) == (3, 0.1, 1.0)
    codes = signal_codes(settings, bench_workcell(tmp_path))
    assert dict(codes.areas) == {"N": 1, "Q1": 2, "Q2": 3}
    assert dict(codes.joint_states) == {"home": 1, "q1": 2, "q2": 3}
    assert settings.state_frame.dlc == settings.event_frame.dlc == 8
    assert settings.bus_kwargs() == {"interface": "socketcan", "channel": "can0",
                                     "ignore_config": True}


def test_bitrate_and_bus_options_reach_can_bus() -> None:
    settings = parse(interface="pcan", bitrate=500000, bus_options={"fd": False})
    assert settings.bus_kwargs() == {
        "interface": "pcan", "channel": "can0", "ignore_config": True, "bitrate": 500000,
        "fd": False,
    }


def test_standard_ids_must_fit_11_bits() -> None:
    too_wide = r"event_id: 2048 is too large; expected an integer <= 2047.*extended_id: true"
    with pytest.raises(SettingsError, match=too_wide):
        parse(event_id=0x800)
    settings = parse(event_id=0x1FFFFFFF, state_id=0x18FF0001, extended_id=True)
    assert settings.event_id == 0x1FFFFFFF
    with pytest.raises(SettingsError, match="state_id: 536870912 is too large"):
        parse(state_id=0x20000000, extended_id=True)


def test_event_and_state_ids_must_differ() -> None:
    with pytest.raises(SettingsError, match="both 0x100"):
        parse(event_id=0x100, state_id=0x100)


def test_area_codes_are_checked_against_the_workcell(tmp_path: Path) -> None:
    workcell = bench_workcell(tmp_path)
    codes = {"N": 10, "Q1": 20, "Q2": 30}
    assert dict(signal_codes(parse(area_codes=codes), workcell).areas) == codes
    with pytest.raises(ComponentError, match="did you mean 'Q1'"):
        signal_codes(parse(area_codes={"N": 1, "Q11": 2, "Q2": 3}), workcell)
    with pytest.raises(ComponentError, match="no code for area 'Q2'"):
        signal_codes(parse(area_codes={"N": 1, "Q1": 2}), workcell)
    with pytest.raises(ComponentError, match="both 'N' and 'Q1'"):
        signal_codes(parse(area_codes={"N": 7, "Q1": 7, "Q2": 3}), workcell)
    with pytest.raises(SettingsError, match=r"area_codes\.N: 0 is too small"):
        parse(area_codes={"N": 0})


def test_layouts_and_reserved_bus_options_are_checked() -> None:
    with pytest.raises(SettingsError, match="state_layout has no 'state' field"):
        parse(state_layout=["area", "counter"])
    with pytest.raises(SettingsError, match="event_layout names 'copy' twice"):
        parse(event_layout=["event", "copy", "copy"])
    with pytest.raises(SettingsError, match="bus_options sets 'channel'"):
        parse(bus_options={"channel": "can1"})


BENCH = """\
reachflow: 1
name: can-bench
sensor: {type: simulated-operator, seed: 3, reaches: 2}
areas:
  N:  {center: [0.30, 0.00, 0.80], radius: 0.08, height: 0.10}
  Q1: {center: [0.80, -0.40, 0.80], radius: 0.08, height: 0.10, critical: true}
outputs:
  - type: can-signals
    interface: virtual
    channel: test
"""


def test_validate_locates_an_id_too_wide_for_11_bits(tmp_path: Path) -> None:
    path = tmp_path / "bench.yaml"
    path.write_text(BENCH + "    state_id: 0x800\n")
    diagnostics = validate_file(path, load_host())
    assert len(diagnostics) == 1
    text = diagnostics[0].format()
    assert text.startswith(f"{path}:11:15: outputs[0].state_id: ")  # the appended line
    assert "extended_id" in text

    path.write_text(BENCH + "    state_id: 0x800\n    extended_id: true\n")
    assert validate_file(path, load_host()) == []


def test_validate_refuses_unknown_keys_and_bad_layout_fields(tmp_path: Path) -> None:
    path = tmp_path / "bench.yaml"
    path.write_text(BENCH + "    repeats: 2\n    state_layout: [state, speed]\n")
    messages = [d.format() for d in validate_file(path, load_host())]
    assert any("outputs[0].repeats" in m and "repeat" in m for m in messages)
    assert any("outputs[0].state_layout" in m and "speed" in m for m in messages)
