"""One python-can bus and the cyclic state task on it, with every failure made a value.

The output decides what to send and when; this class only talks to python-can, and turns
whatever a driver raises (``can.CanError``, ``OSError``, an ``ImportError`` from a missing
vendor library …) into :class:`LinkDown` with a readable message, so nothing a bus does
can escape into the run. ``import can`` happens here, on first use, never at import time
of the plugin.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import can

SEND_TIMEOUT_S = 0.01
"""Longest a send may wait for room in the transmit queue; a full queue (a bus that is
off or has no other node acknowledging) counts as the bus being down."""


class LinkDown(Exception):
    """The bus could not be opened or stopped working; the message says why."""


def import_can() -> Any:
    """python-can, imported on first use (it loads interface modules and is not free)."""
    import can

    return can


def known_interfaces() -> frozenset[str]:
    """python-can's interface names, including those its own plugins add."""
    return frozenset(import_can().VALID_INTERFACES)


class BusLink:
    """A bus opened from ``bus_kwargs``; knows whether it is up."""

    def __init__(self, bus_kwargs: dict[str, Any], description: str) -> None:
        self._kwargs = bus_kwargs
        self.description = description
        """``socketcan can0``: for messages."""
        self._bus: can.BusABC | None = None
        self._cyclic: Any = None
        self._cyclic_error: BaseException | None = None
        self._lock = threading.Lock()

    @property
    def up(self) -> bool:
        return self._bus is not None

    # ------------------------------------------------------------------ open / close

    def connect(self) -> None:
        """Open the bus (closing a previous one first)."""
        self.disconnect()
        can = import_can()
        try:
            self._bus = can.Bus(**self._kwargs)
        except Exception as exc:  # drivers raise anything: CanError, OSError, ImportError …
            raise LinkDown(f"cannot open CAN bus {self.description}: {_describe(exc)}") from None

    def disconnect(self) -> None:
        """Stop the cyclic task and shut the bus down; safe when it is already down."""
        self.stop_cyclic()
        bus, self._bus = self._bus, None
        if bus is not None:
            with contextlib.suppress(Exception):
                bus.shutdown()

    # ------------------------------------------------------------------ frames

    def message(self, arbitration_id: int, data: bytes, *, extended: bool) -> can.Message:
        return import_can().Message(
            arbitration_id=arbitration_id, data=data, is_extended_id=extended
        )

    def send(self, message: can.Message) -> None:
        bus = self._require()
        try:
            bus.send(message, timeout=SEND_TIMEOUT_S)
        except Exception as exc:
            raise LinkDown(
                f"CAN bus {self.description} failed to send 0x{message.arbitration_id:X}: "
                f"{_describe(exc)}"
            ) from None

    def start_cyclic(self, messages: Sequence[can.Message], period_s: float) -> None:
        """Send ``messages`` in turn, one every ``period_s``, until stopped (python-can's
        ``send_periodic``: a kernel broadcast manager on socketcan, a thread elsewhere)."""
        bus = self._require()
        self.stop_cyclic()
        self._cyclic_error = None
        try:
            task = bus.send_periodic(list(messages), period_s)
        except Exception as exc:
            raise LinkDown(
                f"CAN bus {self.description} cannot send the cyclic state frame: "
                f"{_describe(exc)}"
            ) from None
        if hasattr(task, "on_error"):
            # python-can's thread-based task calls this from its thread; returning False
            # stops it quietly, and health() reports the error on the run's thread.
            task.on_error = self._on_cyclic_error
        self._cyclic = task

    def modify_cyclic(self, messages: Sequence[can.Message]) -> None:
        """New content for the cyclic frames without changing their timing."""
        task = self._cyclic
        if task is None:
            return
        try:
            task.modify_data(list(messages))
        except Exception as exc:
            raise LinkDown(
                f"CAN bus {self.description} cannot update the cyclic state frame: "
                f"{_describe(exc)}"
            ) from None

    def stop_cyclic(self) -> None:
        task, self._cyclic = self._cyclic, None
        if task is not None:
            with contextlib.suppress(Exception):
                task.stop()

    @property
    def cyclic_running(self) -> bool:
        return self._cyclic is not None

    # ------------------------------------------------------------------ health

    def health(self) -> str | None:
        """Why the bus is not working (None when it seems fine): a cyclic task that died
        on a send error, or a controller in bus-off (error) state."""
        if self._bus is None:
            return None
        with self._lock:
            error = self._cyclic_error
        if error is not None:
            return f"CAN bus {self.description} stopped sending state frames: {_describe(error)}"
        task = self._cyclic
        thread = getattr(task, "thread", None)
        if task is not None and thread is not None and not thread.is_alive():
            return f"CAN bus {self.description} stopped sending state frames"
        can = import_can()
        try:
            state = self._bus.state
        except Exception:
            return None  # not every interface can say; sends will tell
        if state == can.BusState.ERROR:
            return f"CAN bus {self.description} is in bus-off (error) state"
        return None

    def _on_cyclic_error(self, exc: Exception) -> bool:
        with self._lock:
            self._cyclic_error = exc
        return False

    def _require(self) -> can.BusABC:
        if self._bus is None:
            raise LinkDown(f"CAN bus {self.description} is not open")
        return self._bus


def _describe(exc: BaseException) -> str:
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
