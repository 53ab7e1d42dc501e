"""Options: defaults, ID widths, codes, layouts; located errors from ``validate``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from can_testing import bench_workcell
from reachflow_can.options import parse_options

from reachflow.components import ComponentError
from reachflow.host import load_host
from reachflow.workcell import validate_file


def parse(tmp_path: Path, **options: Any):
    return parse_options({"channel": "can0", **options}, bench_workcell(tmp_path))


def test_defaults(tmp_path: Path) -> None:
    settings = parse(tmp_path)
    assert settings.interface == "socketcan"
    assert (settings.event_id, settings.state_id, settings.extended_id) == (0x6A0, 0x6A1, False)
    assert (settings.repeat, settings.period_s, settings.reconnect_s) == (3, 0.1, 1.0)
    assert dict(settings.codes.areas) == {"N": 1, "Q1": 2, "Q2": 3}
    assert dict(settings.codes.joint_states) == {"home": 1, "q1": 2, "q2": 3}
    assert settings.state_layout.dlc == settings.event_layout.dlc == 8
    assert settings.bus_kwargs() == {"interface": "socketcan", "channel": "can0",
                                     "ignore_config": True}


def test_bitrate_and_bus_options_reach_can_bus(tmp_path: Path) -> None:
    settings = parse(tmp_path, interface="pcan", bitrate=500000, bus_options={"fd": False})
    assert settings.bus_kwargs() == {
        "interface": "pcan", "channel": "can0", "ignore_config": True, "bitrate": 500000,
        "fd": False,
    }


def test_standard_ids_must_fit_11_bits(tmp_path: Path) -> None:
    too_wide = r"event_id 0x800 does not fit 11 bits.*extended_id: true"
    with pytest.raises(ComponentError, match=too_wide):
        parse(tmp_path, event_id=0x800)
    settings = parse(tmp_path, event_id=0x1FFFFFFF, state_id=0x18FF0001, extended_id=True)
    assert settings.event_id == 0x1FFFFFFF
    with pytest.raises(ComponentError, match="29 bits"):
        parse(tmp_path, state_id=0x20000000, extended_id=True)


def test_event_and_state_ids_must_differ(tmp_path: Path) -> None:
    with pytest.raises(ComponentError, match="both 0x100"):
        parse(tmp_path, event_id=0x100, state_id=0x100)


def test_area_codes_are_checked_against_the_workcell(tmp_path: Path) -> None:
    codes = {"N": 10, "Q1": 20, "Q2": 30}
    assert dict(parse(tmp_path, area_codes=codes).codes.areas) == codes
    with pytest.raises(ComponentError, match="did you mean 'Q1'"):
        parse(tmp_path, area_codes={"N": 1, "Q11": 2, "Q2": 3})
    with pytest.raises(ComponentError, match="no code for area 'Q2'"):
        parse(tmp_path, area_codes={"N": 1, "Q1": 2})
    with pytest.raises(ComponentError, match="both 'N' and 'Q1'"):
        parse(tmp_path, area_codes={"N": 7, "Q1": 7, "Q2": 3})


def test_layouts_and_reserved_bus_options_are_checked(tmp_path: Path) -> None:
    with pytest.raises(ComponentError, match="state_layout has no 'state' field"):
        parse(tmp_path, state_layout=["area", "counter"])
    with pytest.raises(ComponentError, match="event_layout names 'copy' twice"):
        parse(tmp_path, event_layout=["event", "copy", "copy"])
    with pytest.raises(ComponentError, match="bus_options sets 'channel'"):
        parse(tmp_path, bus_options={"channel": "can1"})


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
