"""The ``can-signals`` output: pause/resume event frames and a cyclic state frame on CAN.

A PLC or a signal tower on the bus sees every pause and resume at once (an event frame,
sent ``repeat`` times) and the run's state continuously (a state frame every
``period_s`` through python-can's ``send_periodic``, with a rolling counter and a
checksum). Frames that stop arriving, or stop changing their counter, mean "stop": the
cyclic frames stop at the end of the run, and whenever this process dies.

This is a signalling output, not a safety function. A receiver that must stop a machine
needs a safety-rated path (CANopen Safety, a safety PLC, the robot's safeguard-stop
input); this output only helps it stop earlier and say why.

Bus trouble never ends the run: a bus that cannot be opened, a failed send, a cyclic task
that dies or a controller in bus-off is reported once as a ``warning`` event, the bus is
closed, and reopened every ``reconnect_s`` on the run's clock until it works (then a
second warning says so). Event frames due while the bus is down are not queued: a stale
pause is worse than none, and the state frames carry the latest event on reconnect.
"""

from __future__ import annotations

import difflib
import logging
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any

from reachflow import hookimpl
from reachflow.api import ComponentContext, ComponentError, Event, Output
from reachflow_can.frames import EventKind
from reachflow_can.link import BusLink, LinkDown, known_interfaces
from reachflow_can.options import CanSettings, signal_codes
from reachflow_can.signals import SignalState

if TYPE_CHECKING:
    import can

    from reachflow.api import Timer

_log = logging.getLogger(__name__)

COUNTER_MODULUS = 256
"""The state frame's ``counter`` rolls 0-255: one message per value is handed to
``send_periodic``, which sends them in turn (the kernel does it on socketcan)."""

FINAL_FRAME_WAIT_PERIODS = 1.5
"""At the end, wait this many periods (wall time, at most 1 s) before stopping the cyclic
task, so the last state frames (``running`` clear) reach the bus."""


class CanSignals(Output):
    """Sends the run's robot pauses and state to a CAN bus."""

    type_name = "can-signals"
    description = (
        "Pause/resume event frames and a cyclic state frame on a CAN bus (python-can); "
        "a signalling output, not a safety function."
    )
    Settings = CanSettings
    settings: CanSettings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.signals: SignalState | None = None
        self._link: BusLink | None = None
        self._down_reason: str | None = None
        self._outage = False
        """A warning about the bus being down was published and not yet answered."""
        self._warnings: list[str] = []
        self._retry: Timer | None = None
        self._health: Timer | None = None
        self._copies: list[_PendingCopy] = []
        self._cyclic_values: dict[str, int] | None = None
        self._started = False
        self._finished = False
        self.event_frames_sent = 0
        """Event frames (copies included) handed to the bus."""
        self.reconnects = 0
        """Times the bus was reopened after it went down."""

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        if self._link is not None:
            return
        settings = self.settings
        codes = signal_codes(settings, self.context.workcell)
        try:
            interfaces = known_interfaces()
        except ImportError as exc:
            raise ComponentError(
                f"python-can cannot be imported ({exc}); reinstall reachflow-can"
            ) from None
        if settings.interface not in interfaces:
            names = sorted(interfaces)
            close = difflib.get_close_matches(settings.interface, names, n=1)
            hint = f"did you mean {close[0]!r}?" if close else "python-can has " + ", ".join(names)
            raise ComponentError(
                f"interface {settings.interface!r} is not a python-can interface; {hint}"
            )
        self.signals = SignalState(codes)
        self._link = BusLink(settings.bus_kwargs(), settings.describe_bus())
        try:
            self._link.connect()
        except LinkDown as exc:
            self._down_reason = str(exc)  # reported by start(), once outputs listen

    def start(self) -> None:
        if self._started or self._link is None:
            return
        self._started = True
        self._health = self.context.clock.call_every(
            self.settings.period_s, lambda: self._entry(self._check_health)
        )

        def begin() -> None:
            if self._down_reason is not None:
                self._went_down(self._down_reason)
            else:
                self._start_cyclic()

        self._entry(begin)

    def stop(self) -> None:
        """The run is over (also after an error): last frames, then the cyclic frames stop."""
        self._entry(self._finish)

    def close(self) -> None:
        for timer in (self._retry, self._health, *(c.timer for c in self._copies)):
            if timer is not None:
                timer.cancel()
        self._retry = self._health = None
        self._copies.clear()
        self._finished = True
        if self._link is not None:
            self._link.disconnect()

    # ------------------------------------------------------------------ hooks

    @hookimpl
    def reachflow_run_start(self, options: dict[str, Any]) -> None:
        if self.signals is None:
            return
        self.signals.acting = bool(options.get("predict", True))
        self._entry(self._refresh_state_frame)

    @hookimpl
    def reachflow_event(self, event: Event) -> None:
        if self.signals is None or self._finished:
            return
        if event.get("type") not in ("robot", "prediction", "area"):
            return
        self._entry(lambda: self._observe(event))

    @hookimpl
    def reachflow_run_end(self, summary: Event) -> None:
        self._entry(self._finish)

    # ------------------------------------------------------------------ frames

    def _observe(self, event: Event) -> None:
        assert self.signals is not None
        announce = self.signals.observe(event)
        if announce is not None:
            self._send_event(announce)
        self._refresh_state_frame()

    def _send_event(self, kind: EventKind, *, spaced: bool = True) -> None:
        """``repeat`` copies of an event frame: the first now, the others ``repeat_gap_s``
        apart on the run's clock (all at once when the gap is 0 or the run is ending)."""
        assert self.signals is not None
        settings = self.settings
        counter = self.signals.count_event(kind)
        values = {**self.signals.values(), "counter": counter}
        if not self._sending:
            return
        messages = [
            self._message(settings.event_id, settings.event_frame.encode({**values, "copy": i}))
            for i in range(settings.repeat)
        ]
        self._send(messages[0])
        for i, message in enumerate(messages[1:], start=1):
            if not self._sending:  # the first copy took the bus down
                return
            if not spaced or settings.repeat_gap_s == 0:
                self._send(message)
                continue
            copy = _PendingCopy(message)
            send_copy = partial(self._entry, partial(self._send_copy, copy))
            copy.timer = self.context.clock.call_later(i * settings.repeat_gap_s, send_copy)
            self._copies.append(copy)

    def _send_copy(self, copy: _PendingCopy) -> None:
        if copy in self._copies:
            self._copies.remove(copy)
            self._send(copy.message)

    def _send(self, message: can.Message) -> None:
        if not self._sending:
            return
        assert self._link is not None
        try:
            self._link.send(message)
        except LinkDown as exc:
            self._went_down(str(exc))
            return
        if message.arbitration_id == self.settings.event_id:
            self.event_frames_sent += 1

    def _refresh_state_frame(self) -> None:
        """Hand the cyclic task new content when what the state frame says changed."""
        assert self.signals is not None
        values = self.signals.values()
        if values == self._cyclic_values:
            return
        self._cyclic_values = values
        if self._link is None or not self._link.cyclic_running:
            return
        try:
            self._link.modify_cyclic(self._state_messages(values))
        except LinkDown as exc:
            self._went_down(str(exc))

    def _start_cyclic(self) -> None:
        assert self.signals is not None and self._link is not None
        values = self.signals.values()
        self._cyclic_values = values
        try:
            self._link.start_cyclic(self._state_messages(values), self.settings.period_s)
        except LinkDown as exc:
            self._went_down(str(exc))

    def _state_messages(self, values: Mapping[str, int]) -> list[can.Message]:
        layout = self.settings.state_frame
        count = COUNTER_MODULUS if "counter" in layout.fields else 1
        return [
            self._message(self.settings.state_id, layout.encode({**values, "counter": i}))
            for i in range(count)
        ]

    def _message(self, arbitration_id: int, data: bytes) -> can.Message:
        assert self._link is not None
        return self._link.message(arbitration_id, data, extended=self.settings.extended_id)

    @property
    def _sending(self) -> bool:
        return self._started and self._link is not None and self._link.up

    # ------------------------------------------------------------------ the end

    def _finish(self) -> None:
        """Send what is pending, the ``end`` event and a final state; stop the cyclic frames."""
        if self._finished or not self._started:
            return
        self._finished = True
        assert self.signals is not None and self._link is not None
        for timer in (self._retry, self._health):
            if timer is not None:
                timer.cancel()
        self._retry = self._health = None
        pending, self._copies = self._copies, []
        for copy in pending:
            if copy.timer is not None:
                copy.timer.cancel()
            self._send(copy.message)
        self.signals.running = False
        self._send_event(EventKind.END, spaced=False)
        self._refresh_state_frame()
        if self._link.cyclic_running:
            time.sleep(min(FINAL_FRAME_WAIT_PERIODS * self.settings.period_s, 1.0))
        self._link.stop_cyclic()

    # ------------------------------------------------------------------ bus trouble

    def _went_down(self, reason: str) -> None:
        """Close the bus, say so once per outage, and retry on the run's clock."""
        assert self._link is not None
        self._link.disconnect()
        for copy in self._copies:  # a late copy of an old pause is worse than none
            if copy.timer is not None:
                copy.timer.cancel()
        self._copies.clear()
        if not self._outage:
            self._outage = True
            self._warnings.append(
                f"{reason}; CAN signals are not being sent (receivers see no state frames: "
                f"stop); retrying every {self.settings.reconnect_s:g} s"
            )
        if self._retry is None and not self._finished:
            self._retry = self.context.clock.call_later(
                self.settings.reconnect_s, lambda: self._entry(self._reconnect)
            )

    def _reconnect(self) -> None:
        assert self._link is not None
        self._retry = None
        if self._finished:
            return
        try:
            self._link.connect()
        except LinkDown as exc:
            self._went_down(str(exc))
            return
        self._start_cyclic()
        if self._link.up:
            self.reconnects += 1
            if self._outage:
                self._outage = False
                self._warnings.append(
                    f"CAN bus {self._link.description} is back; state frames are sent again"
                )

    def _check_health(self) -> None:
        if self._link is None or not self._link.up:
            return
        problem = self._link.health()
        if problem is not None:
            self._went_down(problem)

    def _entry(self, work: Callable[[], None]) -> None:
        """Run ``work`` so that nothing escapes into the run, then publish its warnings.

        Warnings are published outside the guard: an exception another output raises while
        receiving them is that output's failure, and must reach the run.
        """
        try:
            work()
        except Exception as exc:  # a bug here must not stop the robot's supervision
            reason = f"CAN output failed: {type(exc).__name__}: {exc}"
            try:
                if self._link is not None:
                    self._went_down(reason)
                else:
                    self._warnings.append(reason)
            except Exception:
                self._warnings.append(reason)
        self._flush_warnings()

    def _flush_warnings(self) -> None:
        where = self.context.yaml_path
        while self._warnings:
            message = self._warnings.pop(0)
            message = f"{where}: {message}" if where else message
            if self._finished:  # the summary was the run's last event: log instead
                _log.warning("%s", message)
            else:
                self.context.emit("warning", message=message)


@dataclass(eq=False)
class _PendingCopy:
    """A repeat of an event frame waiting for its time on the run's clock."""

    message: can.Message
    timer: Timer | None = None
