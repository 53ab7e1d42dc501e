"""Helpers for the CAN output tests: a small workcell, the output on a simulated clock,
and receiving frames from python-can's in-process ``virtual`` bus (never udp_multicast,
which would send traffic off this machine)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import can
from reachflow_can import CanSignals

from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, Event
from reachflow.geometry import Area
from reachflow.workcell.model import ComponentConfig, Workcell

EVENT_ID = 0x6A0
STATE_ID = 0x6A1


def bench_workcell(folder: Path) -> Workcell:
    """Areas N (neutral), Q1 and Q2 (critical): codes 1, 2, 3. Joint states home, q1, q2:
    codes 1, 2, 3; q1 reaches into Q1, q2 into Q2."""
    return Workcell(
        path=folder / "bench.yaml",
        name="bench",
        sensor=ComponentConfig("replay", {}, "sensor"),
        areas={
            "N": Area("N", (0.3, 0.0, 0.8), 0.08, 0.1),
            "Q1": Area("Q1", (0.8, -0.4, 0.8), 0.08, 0.1, critical=True),
            "Q2": Area("Q2", (0.8, 0.4, 0.8), 0.08, 0.1, critical=True),
        },
        joint_states={
            "home": (0.0, -1.571, 1.571, -1.571, -1.571, 0.0),
            "q1": (-0.6, -1.1, 1.7, -2.1, -1.571, 0.0),
            "q2": (0.6, -1.1, 1.7, -2.1, -1.571, 0.0),
        },
        critical_map={"q1": "Q1", "q2": "Q2", "home": None},
    )


class Harness:
    """One ``can-signals`` output on a simulated clock, with the events it published."""

    def __init__(self, folder: Path, options: dict[str, Any]) -> None:
        self.clock = SimulatedClock()
        self.events: list[Event] = []
        self.output = CanSignals(
            options,
            ComponentContext(bench_workcell(folder), self.clock, self._emit, "outputs[0]"),
        )

    def _emit(self, type: str, **fields: Any) -> Event:
        event = {"t": round(self.clock.now(), 6), "type": type, **fields}
        self.events.append(event)
        return event

    def start(self) -> Harness:
        self.output.open()
        self.output.start()
        self.output.reachflow_run_start(options={"predict": True})
        return self

    def robot(self, state: str, target: str | None = "q1") -> None:
        self.send("robot", state=state, target=target, reason="test")

    def send(self, type: str, **fields: Any) -> None:
        """Deliver an event to the output the way the run does (its hook)."""
        event = {"t": round(self.clock.now(), 6), "type": type, **fields}
        self.events.append(event)
        self.output.reachflow_event(event)

    def warnings(self) -> list[str]:
        return [e["message"] for e in self.events if e["type"] == "warning"]


def receive(bus: can.BusABC, *, idle_s: float = 0.05, limit_s: float = 5.0) -> list[can.Message]:
    """Every frame that arrives until none has for ``idle_s`` seconds."""
    frames: list[can.Message] = []
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        message = bus.recv(timeout=idle_s)
        if message is None:
            break
        frames.append(message)
    return frames


def receive_for(bus: can.BusABC, seconds: float) -> list[can.Message]:
    """Every frame that arrives within ``seconds`` of wall time."""
    frames: list[can.Message] = []
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        message = bus.recv(timeout=left)
        if message is not None:
            frames.append(message)
    return frames


class BusFault:
    """Makes every ``virtual`` bus send fail with ``message`` while ``on`` is True, the
    way a controller in bus-off does; install with :meth:`install` (a monkeypatch)."""

    def __init__(self, message: str) -> None:
        self.message = message
        self.on = False

    def install(self, monkeypatch: Any) -> BusFault:
        from can.interfaces.virtual import VirtualBus

        real_send = VirtualBus.send
        fault = self

        def send(self, msg, timeout=None):  # type: ignore[no-untyped-def]
            if fault.on:
                raise can.CanOperationError(fault.message)
            return real_send(self, msg, timeout)

        monkeypatch.setattr(VirtualBus, "send", send)
        return self
