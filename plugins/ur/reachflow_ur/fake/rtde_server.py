"""The RTDE side of the fake controller (protocol version 2, as ur_rtde speaks it).

Every message is a 3-byte header (uint16 big-endian size including the header, uint8
type) and a payload. Handled: ``V`` request protocol version, ``v`` controller version,
``O`` output recipe (double frequency + comma-separated names), ``I`` input recipe,
``S`` start, ``P`` pause, ``U`` data (streamed to the client; accepted from it for input
recipes, which is how the speed slider is set), ``M`` text message. An input field can be
owned by one connection only: a second client asking for it gets ``IN_USE``, as on a
real controller.
"""

from __future__ import annotations

import contextlib
import socket
import struct
import threading
import time
from collections.abc import Callable

from reachflow_ur.fake.kinematics import tcp_pose
from reachflow_ur.fake.program import ProgramSim
from reachflow_ur.fake.tcp import TcpServer

HEADER = struct.Struct(">HB")

FORMATS = {
    "DOUBLE": ">d", "UINT32": ">I", "INT32": ">i", "UINT64": ">Q", "UINT8": ">B",
    "BOOL": ">?", "VECTOR6D": ">6d", "VECTOR3D": ">3d", "VECTOR6INT32": ">6i",
    "VECTOR6UINT32": ">6I",
}

_VECTOR6D = [
    "target_q", "target_qd", "target_qdd", "target_current", "target_moment", "actual_q",
    "actual_qd", "actual_current", "joint_control_output", "actual_TCP_pose",
    "actual_TCP_speed", "actual_TCP_force", "target_TCP_pose", "target_TCP_speed",
    "joint_temperatures", "actual_joint_voltage", "ft_raw_wrench", "actual_current_as_torque",
    "payload_inertia",
]
_DOUBLE = [
    "timestamp", "actual_execution_time", "speed_scaling", "target_speed_fraction",
    "actual_momentum", "actual_main_voltage", "actual_robot_voltage", "actual_robot_current",
    "standard_analog_input0", "standard_analog_input1", "standard_analog_output0",
    "standard_analog_output1", "payload",
]

OUTPUT_TYPES: dict[str, str] = {
    **dict.fromkeys(_VECTOR6D, "VECTOR6D"),
    **dict.fromkeys(_DOUBLE, "DOUBLE"),
    "actual_digital_input_bits": "UINT64",
    "actual_digital_output_bits": "UINT64",
    "robot_mode": "INT32",
    "safety_mode": "INT32",
    "joint_mode": "VECTOR6INT32",
    "actual_tool_accelerometer": "VECTOR3D",
    "payload_cog": "VECTOR3D",
    "runtime_state": "UINT32",
    "robot_status_bits": "UINT32",
    "safety_status_bits": "UINT32",
    "output_bit_registers0_to_31": "UINT32",
    "output_bit_registers32_to_63": "UINT32",
    **{f"output_int_register_{i}": "INT32" for i in range(48)},
    **{f"output_double_register_{i}": "DOUBLE" for i in range(48)},
}

_UINT8_INPUTS = [
    "standard_digital_output_mask", "standard_digital_output",
    "configurable_digital_output_mask", "configurable_digital_output",
    "tool_digital_output_mask", "tool_digital_output", "standard_analog_output_mask",
    "standard_analog_output_type",
]

INPUT_TYPES: dict[str, str] = {
    "speed_slider_mask": "UINT32",
    "speed_slider_fraction": "DOUBLE",
    **dict.fromkeys(_UINT8_INPUTS, "UINT8"),
    "standard_analog_output_0": "DOUBLE",
    "standard_analog_output_1": "DOUBLE",
    "input_bit_registers0_to_31": "UINT32",
    "input_bit_registers32_to_63": "UINT32",
    "external_force_torque": "VECTOR6D",
    **{f"input_int_register_{i}": "INT32" for i in range(48)},
    **{f"input_double_register_{i}": "DOUBLE" for i in range(48)},
}

ROBOT_MODE_RUNNING = 7


def pack(kind: int, payload: bytes = b"") -> bytes:
    return HEADER.pack(HEADER.size + len(payload), kind) + payload


def text_message(message: str, source: str = "reachflow fake", level: int = 1) -> bytes:
    """An ``M`` message as protocol version 2 has it (length-prefixed message and source)."""
    m, s = message.encode()[:255], source.encode()[:255]
    return pack(ord("M"), bytes([len(m)]) + m + bytes([len(s)]) + s + bytes([level]))


class InputOwners:
    """Which connection owns which input field (one owner per field, controller-wide)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._owner: dict[str, int] = {}

    def claim(self, session: int, names: list[str]) -> list[str]:
        """Types for ``names``, ``IN_USE`` / ``NOT_FOUND`` where refused; claims the rest
        only when nothing was refused."""
        with self._lock:
            types = []
            for name in names:
                if name not in INPUT_TYPES:
                    types.append("NOT_FOUND")
                elif self._owner.get(name, session) != session:
                    types.append("IN_USE")
                else:
                    types.append(INPUT_TYPES[name])
            if all(t in FORMATS for t in types):
                for name in names:
                    self._owner[name] = session
            return types

    def release(self, session: int) -> None:
        with self._lock:
            for name in [n for n, s in self._owner.items() if s == session]:
                del self._owner[name]


class RtdeSession:
    """One client connection: answers requests on its own thread; streams when started."""

    def __init__(self, sock: socket.socket, number: int, server: RtdeServer) -> None:
        self.sock = sock
        self.number = number
        self.server = server
        self.send_lock = threading.Lock()
        self.output_names: list[str] = []
        self.output_id = 0
        self.every = 1
        self.started = False
        self.inputs: dict[int, list[str]] = {}
        self.closed = False

    def send(self, data: bytes) -> None:
        with self.send_lock:
            try:
                self.sock.sendall(data)
            except OSError:
                self.closed = True

    def serve(self) -> None:
        try:
            while not self.closed:
                header = _read_exact(self.sock, HEADER.size)
                if header is None:
                    break
                size, kind = HEADER.unpack(header)
                payload = _read_exact(self.sock, size - HEADER.size) if size > HEADER.size else b""
                if payload is None:
                    break
                self.handle(chr(kind), payload)
        finally:
            self.closed = True
            self.server.owners.release(self.number)
            with contextlib.suppress(OSError):
                self.sock.close()

    def handle(self, kind: str, payload: bytes) -> None:
        server = self.server
        if kind == "V":
            (version,) = struct.unpack(">H", payload[:2])
            self.send(pack(ord("V"), bytes([1 if version in (1, 2) else 0])))
        elif kind == "v":
            self.send(pack(ord("v"), struct.pack(">4I", *server.version)))
        elif kind == "O":
            (frequency,) = struct.unpack(">d", payload[:8])
            names = [n for n in payload[8:].decode().split(",") if n]
            types = [OUTPUT_TYPES.get(n, "NOT_FOUND") for n in names]
            ok = "NOT_FOUND" not in types and 0 < frequency <= server.frequency
            self.output_names = names if ok else []
            self.output_id = 1 if ok else 0
            self.every = max(1, round(server.frequency / frequency)) if ok else 1
            self.send(pack(ord("O"), bytes([self.output_id]) + ",".join(types).encode()))
        elif kind == "I":
            names = [n for n in payload.decode().split(",") if n]
            types = server.owners.claim(self.number, names)
            recipe = 0
            if all(t in FORMATS for t in types):
                recipe = len(self.inputs) + 1
                self.inputs[recipe] = names
            self.send(pack(ord("I"), bytes([recipe]) + ",".join(types).encode()))
        elif kind == "S":
            self.started = bool(self.output_names)
            self.send(pack(ord("S"), bytes([1 if self.started else 0])))
        elif kind == "P":
            self.started = False
            self.send(pack(ord("P"), bytes([1])))
        elif kind == "U":
            self.receive_inputs(payload)
        # "M" from a client (a log line for the controller) needs no answer.

    def receive_inputs(self, payload: bytes) -> None:
        recipe = payload[0]
        names = self.inputs.get(recipe)
        if names is None:
            self.send(text_message(f"unknown input recipe {recipe}", level=2))
            return
        values: dict[str, object] = {}
        offset = 1
        for name in names:
            fmt = struct.Struct(FORMATS[INPUT_TYPES[name]])
            unpacked = fmt.unpack_from(payload, offset)
            values[name] = unpacked[0] if len(unpacked) == 1 else unpacked
            offset += fmt.size
        self.server.apply_inputs(values)


class RtdeServer(TcpServer):
    """Accepts RTDE clients and streams the program state to the started ones."""

    def __init__(
        self,
        sim: ProgramSim,
        host: str,
        port: int,
        *,
        version: tuple[int, int, int, int],
        frequency: float,
        log: Callable[[str], None],
    ) -> None:
        self.sim = sim
        self.version = version
        self.frequency = frequency
        self.owners = InputOwners()
        self._log = log
        super().__init__(host, port)
        self._sessions: list[RtdeSession] = []
        self._lock = threading.Lock()
        self._counter = 0
        self._started_at = time.monotonic()

    def serve_forever(self) -> None:
        threading.Thread(target=self._control_loop, daemon=True).start()
        super().serve_forever()

    def accepted(self, sock: socket.socket) -> None:
        with self._lock:
            self._counter += 1
            session = RtdeSession(sock, self._counter, self)
            self._sessions.append(session)
        threading.Thread(target=session.serve, daemon=True).start()

    def apply_inputs(self, values: dict[str, object]) -> None:
        mask = values.get("speed_slider_mask")
        if mask == 1 and "speed_slider_fraction" in values:
            fraction = float(values["speed_slider_fraction"])  # type: ignore[arg-type]
            with self.sim.lock:
                self.sim.slider = min(max(fraction, 0.0), 1.0)
            self._log(f"rtde {time.monotonic_ns()} speed_slider {fraction:g}")

    def _control_loop(self) -> None:
        """One control cycle per period: advance the arm, stream to every started client."""
        period = 1.0 / self.frequency
        cycle = 0
        next_at = time.monotonic()
        last = next_at
        while not self._stop.is_set():
            now = time.monotonic()
            self.sim.step(now - last)
            last = now
            cycle += 1
            with self._lock:
                self._sessions = [s for s in self._sessions if not s.closed]
                sessions = list(self._sessions)
            streaming = [s for s in sessions if s.started and cycle % s.every == 0]
            if streaming:
                values = self._values(now)
                for session in streaming:
                    session.send(self._package(session, values))
            next_at += period
            delay = next_at - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                next_at = time.monotonic()

    def _values(self, now: float) -> dict[str, object]:
        sim = self.sim
        with sim.lock:
            running = sim.runtime_state in (2, 3, 4, 5)
            values: dict[str, object] = {
                "timestamp": now - self._started_at,
                "actual_q": tuple(sim.q),
                "target_q": tuple(sim.q),
                "actual_qd": tuple(sim.qd),
                "actual_TCP_pose": tcp_pose(sim.q),
                "target_qd": tuple(sim.qd),
                "runtime_state": sim.runtime_state,
                "robot_mode": ROBOT_MODE_RUNNING,
                "safety_mode": sim.safety_mode,
                "target_speed_fraction": sim.slider,
                "speed_scaling": sim.speed_scaling,
                "robot_status_bits": 0b01 | (0b10 if running else 0),
                "safety_status_bits": 1,
            }
            for index, value in sim.registers.items():
                values[f"output_int_register_{index}"] = value
        return values

    def _package(self, session: RtdeSession, values: dict[str, object]) -> bytes:
        body = bytearray([session.output_id])
        for name in session.output_names:
            kind = OUTPUT_TYPES[name]
            fmt = FORMATS[kind]
            default: object = (0,) * int(fmt[1]) if fmt[1].isdigit() else 0
            value = values.get(name, default)
            values_ = value if isinstance(value, tuple) else (value,)
            body += struct.pack(fmt, *values_)
        return pack(ord("U"), bytes(body))


def _read_exact(sock: socket.socket, n: int) -> bytes | None:
    data = b""
    while len(data) < n:
        try:
            chunk = sock.recv(n - len(data))
        except OSError:
            return None
        if not chunk:
            return None
        data += chunk
    return data
