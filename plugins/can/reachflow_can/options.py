"""The ``can-signals`` options, declared once, and what follows from them.

:class:`CanSettings` gives the schema (types, ranges, 11-bit IDs without
``extended_id``, checked with file and line at ``reachflow validate``) and the checks
across options (two IDs that must differ, layouts a receiver can use).
:func:`signal_codes` checks what needs the workcell (area and joint-state names); it
raises :class:`~reachflow.components.ComponentError` with a one-line fix.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator, Mapping
from typing import Any, ClassVar

from reachflow.api import ComponentError, Settings, Workcell, option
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




def _codes_option(what: str, names: str) -> Any:
    """``area_codes`` and ``joint_state_codes``: name to byte, by default numbered from 1."""
    return option(
        None,
        minimum=1,
        maximum=255,
        description=f"{what.capitalize()} name to its byte (1-255; 0 means none). Default: "
        f"the workcell's {names} in file order, 1-based. When given, every {what} needs one, "
        "and no two share a code.",
        default_text=f"{names} in file order, 1-based",
        schema={"propertyNames": {"minLength": 1}},
    )


def _layout_option(default: tuple[str, ...], frame: str) -> Any:
    """``state_layout`` and ``event_layout``: one field per byte of the frame."""
    return option(
        default,
        enum=FIELDS,
        min_items=1,
        max_items=MAX_DLC,
        description=f"Payload of the {frame}: one field per byte, in order (the frame's length "
        "is the number of fields). Fields: " + ", ".join(FIELDS) + "; see the plugin README.",
    )

_ELEVEN_BITS = {
    "type": "integer",
    "maximum": STANDARD_ID_MAX,
    "description": "An 11-bit ID, at most 0x7FF (2047); set extended_id: true for 29-bit IDs.",
}


class CanSettings(Settings):
    """The ``can-signals`` options; the frames' layouts and the bus arguments follow."""

    interface: str = option(
        "socketcan",
        min_length=1,
        description="python-can interface: socketcan, pcan, kvaser, vector, ixxat, slcan, "
        "virtual ...; a name python-can does not know is an error with a did-you-mean.",
    )
    channel: str | int = option(
        description="The interface's channel: can0 (socketcan), PCAN_USBBUS1 (pcan), 0 …"
    )
    bitrate: int | None = option(
        None,
        minimum=1000,
        maximum=1000000,
        description="Bit rate in bit/s, for interfaces that set it when opening (pcan, "
        "kvaser …); socketcan takes it from `ip link`. Default: the interface's own.",
        default_text="the interface's",
    )
    bus_options: dict[str, Any] = option(
        {},
        description="More keyword arguments for python-can's can.Bus (interface-specific).",
    )
    event_id: int = option(
        DEFAULT_EVENT_ID,
        minimum=0,
        maximum=EXTENDED_ID_MAX,
        description="Arbitration ID of the event frame (pause, resume …); 0x6A0 by default.",
        default_text="`0x6A0`",
    )
    state_id: int = option(
        DEFAULT_STATE_ID,
        minimum=0,
        maximum=EXTENDED_ID_MAX,
        description="Arbitration ID of the cyclic state frame; 0x6A1 by default. It must "
        "differ from event_id.",
        default_text="`0x6A1`",
    )
    extended_id: bool = option(
        False,
        description="29-bit (extended) arbitration IDs, up to 0x1FFFFFFF; false: 11-bit IDs "
        "(at most 0x7FF).",
    )
    repeat: int = option(
        3, minimum=1, maximum=16, description="Copies of each event frame (the first at once)."
    )
    repeat_gap_s: float = option(
        0.01,
        minimum=0,
        maximum=1,
        description="Seconds between copies of an event frame, on the run's clock (0: back "
        "to back).",
    )
    period_s: float = option(
        0.1,
        minimum=0.001,
        maximum=10,
        description="Period of the cyclic state frame, seconds (wall time). A receiver "
        "should treat no valid state frame for a few periods as 'stop'.",
    )
    reconnect_s: float = option(
        1.0,
        exclusive_minimum=0,
        maximum=3600,
        description="Seconds between attempts to reopen a bus that failed or went down, on "
        "the run's clock.",
    )
    area_codes: dict[str, int] | None = _codes_option("area", "areas")
    joint_state_codes: dict[str, int] | None = _codes_option("joint state", "joint states")
    state_layout: tuple[str, ...] = _layout_option(DEFAULT_STATE_LAYOUT, "cyclic state frame")
    event_layout: tuple[str, ...] = _layout_option(DEFAULT_EVENT_LAYOUT, "event frame")
    checksum: str = option(
        "crc8",
        enum=sorted(CHECKSUMS),
        description="How the `checksum` byte is computed over the frame's other bytes: crc8 "
        "(CRC-8 SAE J1850, as AUTOSAR E2E), xor, or sum (modulo 256).",
    )

    # Without extended_id: true, IDs must fit 11 bits.
    schema_extra: ClassVar[Mapping[str, Any]] = {
        "if": {
            "not": {"required": ["extended_id"], "properties": {"extended_id": {"const": True}}}
        },
        "then": {"properties": {"event_id": _ELEVEN_BITS, "state_id": _ELEVEN_BITS}},
    }

    def problems(self) -> Iterator[str]:
        if self.event_id == self.state_id:
            yield (
                f"event_id and state_id are both 0x{self.event_id:X}; give them different IDs"
            )
        reserved = sorted(RESERVED_BUS_OPTIONS & set(self.bus_options))
        if reserved:
            yield (
                f"bus_options sets {reserved[0]!r}; use the option of that name beside "
                "bus_options"
            )
        for name, needs in (("state_layout", "state"), ("event_layout", "event")):
            problem = layout_problem(getattr(self, name), needs=needs)
            if problem is not None:
                yield f"{name} {problem}"

    @property
    def state_frame(self) -> Layout:
        """The state frame's payload, ``state_layout`` with the ``checksum``."""
        return Layout(self.state_layout, self.checksum)

    @property
    def event_frame(self) -> Layout:
        """The event frame's payload, ``event_layout`` with the ``checksum``."""
        return Layout(self.event_layout, self.checksum)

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


def signal_codes(settings: CanSettings, workcell: Workcell) -> Codes:
    """The byte of every area and joint state: the options' codes checked against the
    workcell, or the workcell's names numbered from 1.

    :raises ComponentError: a code for a name the workcell lacks, a name without a code,
        two names with one code (one line, with the fix).
    """
    return Codes(
        areas=_codes(settings.area_codes, list(workcell.areas), "area_codes", "area"),
        joint_states=_codes(
            settings.joint_state_codes,
            list(workcell.joint_states),
            "joint_state_codes",
            "joint state",
        ),
        critical_map=dict(workcell.critical_map),
        critical_areas=frozenset(workcell.critical_areas),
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
        if code in seen:
            raise ComponentError(
                f"{key} gives code {code} to both {seen[code]!r} and {name!r}; codes must differ"
            )
        seen[code] = name
    return dict(given)
