"""The RTDE receive link: robot state, judged alive by its timestamp, restored in the background.

``RTDEReceiveInterface.isConnected()`` stays true after the controller goes silent (a
pulled cable, a hung controller): the socket is still open, nothing arrives. What proves
the link alive is the controller's own ``timestamp`` advancing from one poll to the next,
so that is the test here, against the wall clock.

Two things about ur_rtde shape this module:

- Its constructor holds the GIL until the first data package arrives, so it is called
  once, in ``open()``. ``disconnect()`` and ``reconnect()`` release the GIL, so a lost
  link is restored from a background thread with those, while the run thread goes on.
- Dropping the interface object sleeps 0.5 s with the GIL held (its destructor calls
  ``disconnect()``), so it is dropped only in :meth:`RtdeReceiver.close`.
"""

from __future__ import annotations

import contextlib
import importlib
import socket
import struct
import time
from collections.abc import Callable
from typing import Any, Protocol

from reachflow.api import ComponentError, native_output_to_log
from reachflow_ur.rtde_state import (
    CB3_FREQUENCY_HZ,
    E_SERIES_FREQUENCY_HZ,
    E_SERIES_MAJOR_VERSION,
    RTDE_PORT,
    UPPER_USER_INT_REGISTERS,
    RtdeSample,
    recipe,
)


class LinkLost(Exception):
    """A link to the controller stopped working; the message says which and why."""


class ReceiveInterface(Protocol):
    """The part of ``rtde_receive.RTDEReceiveInterface`` reachflow uses."""

    def getTimestamp(self) -> float: ...
    def getActualQ(self) -> list[float]: ...
    def getActualQd(self) -> list[float]: ...
    def getRuntimeState(self) -> int: ...
    def getSafetyMode(self) -> int: ...
    def getTargetSpeedFraction(self) -> float: ...
    def getOutputIntRegister(self, index: int) -> int: ...
    def getActualTCPPose(self) -> list[float]: ...
    def isConnected(self) -> bool: ...
    def disconnect(self) -> None: ...
    def reconnect(self) -> bool: ...


ReceiveFactory = Callable[[str, float, list[str], bool], ReceiveInterface]


def import_ur_rtde(module: str) -> Any:
    """ur_rtde's modules, imported when first needed (they are heavy)."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ComponentError(
            f"ur_rtde is not installed or does not load ({exc}); install it with "
            "`pip install ur-rtde==1.6.5` (the ur plugin's dependency)"
        ) from None


def ur_rtde_receive(
    host: str, frequency: float, variables: list[str], upper_range: bool
) -> ReceiveInterface:
    """The production interface. Asks the controller's version first, over a socket with a
    timeout: ur_rtde's constructor holds the GIL with no timeout of its own, and waits
    forever for data a controller will not send at a rate above its own."""
    major = controller_major_version(host)
    limit = E_SERIES_FREQUENCY_HZ if major >= E_SERIES_MAJOR_VERSION else CB3_FREQUENCY_HZ
    if frequency > limit:
        raise RuntimeError(
            f"frequency: {frequency:g} Hz is more than this controller streams "
            f"({limit:g} Hz on {'e-Series' if major >= E_SERIES_MAJOR_VERSION else 'CB3'})"
        )
    rtde_receive = import_ur_rtde("rtde_receive")
    with native_output_to_log("reachflow_ur"):  # boost's own line when it fails
        return rtde_receive.RTDEReceiveInterface(
            host, frequency, variables, False, upper_range
        )


def controller_major_version(host: str, timeout_s: float = 2.0) -> int:
    """The controller's major version (3 CB3, 5 e-Series) over a short RTDE exchange."""
    try:
        with socket.create_connection((host, RTDE_PORT), timeout=timeout_s) as sock:
            sock.sendall(struct.pack(">HBH", 5, ord("V"), 2))
            _read_message(sock)
            sock.sendall(struct.pack(">HB", 3, ord("v")))
            kind, payload = _read_message(sock)
    except OSError as exc:
        raise RuntimeError(f"Could not connect to {host}:{RTDE_PORT}: {exc}") from None
    if kind != ord("v") or len(payload) < 16:
        raise RuntimeError(f"{host}:{RTDE_PORT} does not answer like a UR RTDE server")
    return int(struct.unpack(">4I", payload[:16])[0])


def _read_message(sock: socket.socket) -> tuple[int, bytes]:
    header = _read_exact(sock, 3)
    size, kind = struct.unpack(">HB", header)
    return kind, _read_exact(sock, max(0, size - 3))


def _read_exact(sock: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise OSError("connection closed")
        data += chunk
    return data


def port_open(host: str, port: int, timeout_s: float) -> bool:
    """Whether something accepts connections there; a cheap check before ur_rtde's
    ``reconnect()``, whose connect has no timeout of its own."""
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False


class Liveness:
    """Alive while the controller timestamp keeps changing within ``timeout_s`` (wall time).

    A restarted controller starts its timestamp again from zero, so *changing* counts,
    not only increasing.
    """

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self._last: float | None = None
        self._since = 0.0

    def reset(self, wall: float) -> None:
        self._last, self._since = None, wall

    def observe(self, timestamp: float, wall: float) -> bool:
        if timestamp != self._last:
            self._last, self._since = timestamp, wall
            return True
        return wall - self._since <= self.timeout_s

    def silent_for(self, wall: float) -> float:
        return wall - self._since


class RtdeReceiver:
    """Reads :class:`RtdeSample` from the controller; raises :class:`LinkLost` when silent."""

    def __init__(
        self,
        host: str,
        *,
        frequency: float | None,
        target_register: int | None,
        timeout_s: float,
        factory: ReceiveFactory | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.host = host
        self.frequency = frequency
        self.target_register = target_register
        self.variables = recipe(target_register)
        self._factory = factory or ur_rtde_receive
        self._clock = clock
        self._liveness = Liveness(timeout_s)
        self._interface: ReceiveInterface | None = None

    @property
    def interface(self) -> ReceiveInterface | None:
        return self._interface

    def open(self) -> None:
        """Connect (blocking); raises :class:`LinkLost` with advice when it cannot."""
        upper = self.target_register in UPPER_USER_INT_REGISTERS
        frequency = -1.0 if self.frequency is None else float(self.frequency)
        try:
            self._interface = self._factory(self.host, frequency, self.variables, upper)
        except RuntimeError as exc:
            raise LinkLost(_describe_connect_error(self.host, exc)) from None
        self._liveness.reset(self._clock())

    def read(self) -> RtdeSample:
        """The latest sample; raises :class:`LinkLost` once the timestamp stops advancing."""
        interface = self._interface
        if interface is None:
            raise LinkLost("the RTDE link is not connected")
        try:
            sample = _sample(interface, self.target_register)
        except (RuntimeError, ValueError) as exc:
            raise LinkLost(f"the RTDE link failed: {exc}") from None
        wall = self._clock()
        if not self._liveness.observe(sample.timestamp, wall):
            raise LinkLost(
                f"no new RTDE data from {self.host} for "
                f"{self._liveness.silent_for(wall):.2f} s (robot link lost)"
            )
        return sample

    def tcp_position(self) -> tuple[float, float, float]:
        """The actual TCP position in the base frame (metres), read now; raises
        :class:`LinkLost` when the link is not up."""
        interface = self._interface
        if interface is None:
            raise LinkLost("the RTDE link is not connected")
        try:
            x, y, z = (float(v) for v in interface.getActualTCPPose()[:3])
        except (RuntimeError, ValueError) as exc:
            raise LinkLost(f"the RTDE link failed: {exc}") from None
        return (x, y, z)

    def restore(self, probe_timeout_s: float = 1.0) -> None:
        """Reconnect (blocking; call it from a background thread). Raises :class:`LinkLost`."""
        interface = self._interface
        if interface is None:
            self.open()
            return
        with contextlib.suppress(RuntimeError):
            interface.disconnect()
        if not port_open(self.host, RTDE_PORT, probe_timeout_s):
            raise LinkLost(f"{self.host}:{RTDE_PORT} does not accept connections")
        try:
            connected = interface.reconnect()
        except RuntimeError as exc:
            raise LinkLost(_describe_connect_error(self.host, exc)) from None
        if not connected:
            raise LinkLost(f"ur_rtde could not reconnect to {self.host}")
        self._liveness.reset(self._clock())

    def close(self) -> None:
        interface, self._interface = self._interface, None
        if interface is not None:
            with contextlib.suppress(RuntimeError):
                interface.disconnect()


def _sample(interface: ReceiveInterface, register: int | None) -> RtdeSample:
    return RtdeSample(
        timestamp=float(interface.getTimestamp()),
        q=tuple(interface.getActualQ()),
        qd=tuple(interface.getActualQd()),
        runtime_state=int(interface.getRuntimeState()),
        safety_mode=int(interface.getSafetyMode()),
        speed_fraction=float(interface.getTargetSpeedFraction()),
        register=None if register is None else int(interface.getOutputIntRegister(register)),
    )


def _describe_connect_error(host: str, exc: Exception) -> str:
    text = " ".join(str(exc).split())
    if text.startswith("frequency:"):
        return text
    if "was not found by the controller" in text:
        return (
            f"the controller at {host} does not offer an RTDE output reachflow needs ({text}); "
            "PolyScope 3.4 or newer (CB3) or 5.0 or newer (e-Series) is required"
        )
    return (
        f"cannot connect to RTDE at {host}:{RTDE_PORT} ({text}); check `host:`, that the "
        "controller is on and that RTDE is enabled (e-Series: Settings > Security > Services)"
    )
