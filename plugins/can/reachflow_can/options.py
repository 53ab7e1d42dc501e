"""The ``can-signals`` options: their JSON Schema, and their meaning once checked.

The schema catches what a schema can (types, ranges, 11-bit IDs without
``extended_id``), with file and line, at ``reachflow validate``. :func:`parse_options`
checks what needs the workcell (area and joint-state names) and fills the defaults; it
raises :class:`~reachflow.components.ComponentError` with a one-line fix.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from reachflow.components import ComponentError
from reachflow.workcell.model import Workcell
from reachflow_can.frames import (
    CHECKSUMS,
    DEFAULT_EVENT_LAYOUT,
    DEFAULT_STATE_LAYOUT,
    FIELDS,
    MAX_DLC,
    Layout,
    layout_problem,
)
from reachflow_can.signals import Codes

STANDARD_ID_MAX = 0x7FF
EXTENDED_ID_MAX = 0x1FFFFFFF
DEFAULT_EVENT_ID = 0x6A0
DEFAULT_STATE_ID = 0x6A1
RESERVED_BUS_OPTIONS = frozenset({"interface", "channel", "bitrate", "ignore_config", "bustype"})


def _layout_schema(default: tuple[str, ...], what: str) -> dict[str, Any]:
    return {
        "type": "array",
        "items": {"enum": list(FIELDS)},
        "minItems": 1,
        "maxItems": MAX_DLC,
        "default": list(default),
        "description": (
            f"Payload of the {what}: one field per byte, in order (the frame's length is the "
            "number of fields). Fields: " + ", ".join(FIELDS) + "; see the plugin README."
        ),
    }


def _codes_schema(what: str) -> dict[str, Any]:
    return {
        "type": "object",
        "propertyNames": {"minLength": 1},
        "additionalProperties": {"type": "integer", "minimum": 1, "maximum": 255},
        "description": (
            f"{what} name to its byte (1-255; 0 means none). Default: the workcell's "
            f"{what.lower()}s in file order, 1-based. When given, every {what.lower()} needs one."
        ),
    }


OPTIONS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "interface": {
            "type": "string",
            "minLength": 1,
            "default": "socketcan",
            "description": (
                "python-can interface: socketcan, pcan, kvaser, vector, ixxat, slcan, virtual ..."
            ),
        },
        "channel": {
            "type": ["string", "integer"],
            "description": "The interface's channel: can0 (socketcan), PCAN_USBBUS1 (pcan), 0 …",
        },
        "bitrate": {
            "type": "integer",
            "minimum": 1000,
            "maximum": 1000000,
            "description": (
                "Bit rate in bit/s, for interfaces that set it when opening (pcan, kvaser …); "
                "socketcan takes it from `ip link`. Default: the interface's own."
            ),
        },
        "bus_options": {
            "type": "object",
            "default": {},
            "description": "More keyword arguments for python-can's can.Bus (interface-specific).",
        },
        "event_id": {
            "type": "integer",
            "minimum": 0,
            "maximum": EXTENDED_ID_MAX,
            "default": DEFAULT_EVENT_ID,
            "description": "Arbitration ID of the event frame (pause, resume …); 0x6A0 by default.",
        },
        "state_id": {
            "type": "integer",
            "minimum": 0,
            "maximum": EXTENDED_ID_MAX,
            "default": DEFAULT_STATE_ID,
            "description": "Arbitration ID of the cyclic state frame; 0x6A1 by default.",
        },
        "extended_id": {
            "type": "boolean",
            "default": False,
            "description": "29-bit (extended) arbitration IDs; false: 11-bit IDs (at most 0x7FF).",
        },
        "repeat": {
            "type": "integer",
            "minimum": 1,
            "maximum": 16,
            "default": 3,
            "description": "Copies of each event frame (the first at once).",
        },
        "repeat_gap_s": {
            "type": "number",
            "minimum": 0,
            "maximum": 1,
            "default": 0.01,
            "description": "Seconds between copies of an event frame, on the run's clock.",
        },
        "period_s": {
            "type": "number",
            "minimum": 0.001,
            "maximum": 10,
            "default": 0.1,
            "description": (
                "Period of the cyclic state frame, seconds. A receiver should treat no valid "
                "state frame for a few periods as 'stop'."
            ),
        },
        "reconnect_s": {
            "type": "number",
            "exclusiveMinimum": 0,
            "maximum": 3600,
            "default": 1.0,
            "description": "Seconds between attempts to reopen a bus that failed or went down.",
        },
        "area_codes": _codes_schema("Area"),
        "joint_state_codes": _codes_schema("Joint state"),
        "state_layout": _layout_schema(DEFAULT_STATE_LAYOUT, "cyclic state frame"),
        "event_layout": _layout_schema(DEFAULT_EVENT_LAYOUT, "event frame"),
        "checksum": {
            "enum": sorted(CHECKSUMS),
            "default": "crc8",
            "description": (
                "How the `checksum` byte is computed over the frame's other bytes: crc8 "
                "(CRC-8 SAE J1850, as AUTOSAR E2E), xor, or sum (modulo 256)."
            ),
        },
    },
    "required": ["channel"],
    # Without extended_id: true, IDs must fit 11 bits.
    "if": {
        "not": {"required": ["extended_id"], "properties": {"extended_id": {"const": True}}}
    },
    "then": {
        "properties": {
            name: {
                "type": "integer",
                "maximum": STANDARD_ID_MAX,
                "description": (
                    "An 11-bit ID, at most 0x7FF (2047); set extended_id: true for 29-bit IDs."
                ),
            }
            for name in ("event_id", "state_id")
        }
    },
}


@dataclass(frozen=True)
class CanOptions:
    """The checked options, defaults filled in."""

    interface: str
    channel: str | int
    bitrate: int | None
    bus_options: dict[str, Any]
    event_id: int
    state_id: int
    extended_id: bool
    repeat: int
    repeat_gap_s: float
    period_s: float
    reconnect_s: float
    state_layout: Layout
    event_layout: Layout
    codes: Codes

    def bus_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``can.Bus``; the user's ``~/.canrc`` is ignored on purpose:
        the workcell file is the whole configuration."""
        kwargs: dict[str, Any] = dict(self.bus_options)
        kwargs.update(interface=self.interface, channel=self.channel, ignore_config=True)
        if self.bitrate is not None:
            kwargs["bitrate"] = self.bitrate
        return kwargs

    def describe_bus(self) -> str:
        """``socketcan can0``: how messages name the bus."""
        return f"{self.interface} {self.channel}"


def parse_options(options: Mapping[str, Any], workcell: Workcell) -> CanOptions:
    """Check ``options`` against the workcell and fill in the defaults."""
    props = OPTIONS_SCHEMA["properties"]

    def get(name: str) -> Any:
        return options.get(name, props[name].get("default"))

    if "channel" not in options:
        raise ComponentError("no channel given; add e.g. `channel: can0`")
    extended = bool(get("extended_id"))
    limit = EXTENDED_ID_MAX if extended else STANDARD_ID_MAX
    ids = {}
    for name in ("event_id", "state_id"):
        value = get(name)
        if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= limit:
            hint = "" if extended else "; set extended_id: true for 29-bit IDs"
            shown = f"0x{value:X}" if isinstance(value, int) and value >= 0 else repr(value)
            raise ComponentError(
                f"{name} {shown} does not fit {29 if extended else 11} bits "
                f"(0 to 0x{limit:X}){hint}"
            )
        ids[name] = value
    if ids["event_id"] == ids["state_id"]:
        raise ComponentError(
            f"event_id and state_id are both 0x{ids['event_id']:X}; give them different IDs"
        )
    bus_options = dict(get("bus_options") or {})
    reserved = sorted(RESERVED_BUS_OPTIONS & set(bus_options))
    if reserved:
        raise ComponentError(
            f"bus_options sets {reserved[0]!r}; use the option of that name beside bus_options"
        )
    checksum = get("checksum")
    layouts = {}
    for name, needs in (("state_layout", "state"), ("event_layout", "event")):
        fields = tuple(get(name))
        problem = layout_problem(fields, needs=needs)
        if problem is not None:
            raise ComponentError(f"{name} {problem}")
        layouts[name] = Layout(fields, checksum)
    codes = Codes(
        areas=_codes(options.get("area_codes"), list(workcell.areas), "area_codes", "area"),
        joint_states=_codes(
            options.get("joint_state_codes"),
            list(workcell.joint_states),
            "joint_state_codes",
            "joint state",
        ),
        critical_map=dict(workcell.critical_map),
        critical_areas=frozenset(workcell.critical_areas),
    )
    return CanOptions(
        interface=str(get("interface")),
        channel=options["channel"],
        bitrate=options.get("bitrate"),
        bus_options=bus_options,
        event_id=ids["event_id"],
        state_id=ids["state_id"],
        extended_id=extended,
        repeat=int(get("repeat")),
        repeat_gap_s=float(get("repeat_gap_s")),
        period_s=float(get("period_s")),
        reconnect_s=float(get("reconnect_s")),
        state_layout=layouts["state_layout"],
        event_layout=layouts["event_layout"],
        codes=codes,
    )


def _codes(
    given: Mapping[str, int] | None, names: list[str], key: str, what: str
) -> dict[str, int]:
    """Name to byte: the user's codes checked against ``names``, or ``names`` 1-based."""
    if given is None:
        if len(names) > 255:
            raise ComponentError(
                f"the workcell has {len(names)} {what}s, more than a byte can number; "
                f"give {key} for the ones a receiver needs"
            )
        return {name: i for i, name in enumerate(names, start=1)}
    for name in given:
        if name not in names:
            close = difflib.get_close_matches(name, names, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else f"; {what}s are {', '.join(names)}"
            raise ComponentError(f"{key} names {what} {name!r}, which the workcell lacks{hint}")
    missing = [name for name in names if name not in given]
    if missing:
        raise ComponentError(
            f"{key} has no code for {what} {missing[0]!r}; give every {what} a code (1-255)"
        )
    seen: dict[int, str] = {}
    for name, code in given.items():
        if not isinstance(code, int) or isinstance(code, bool) or not 1 <= code <= 255:
            raise ComponentError(f"{key}.{name} is {code!r}; codes are 1 to 255 (0 means none)")
        if code in seen:
            raise ComponentError(
                f"{key} gives code {code} to both {seen[code]!r} and {name!r}; codes must differ"
            )
        seen[code] = name
    return dict(given)
