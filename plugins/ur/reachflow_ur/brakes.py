"""The two brakes of the pendant modes: Dashboard pause/play, and the speed slider.

Neither uses a protective stop: a protective stop needs 5 s before it can be unlocked,
and too many of them in 8 hours raise a controller fault. Routine pauses go through the
program's own pause (Dashboard) or its speed (slider), as an operator would.
"""

from __future__ import annotations

import contextlib
import re
import time
from collections.abc import Callable
from typing import Any

from reachflow.api import ComponentError
from reachflow_ur.dashboard import (
    PAUSE_OK,
    PLAY_OK,
    REMOTE_CONTROL_ADVICE,
    DashboardClient,
    DashboardError,
    is_remote_control_refusal,
    refusal_message,
)
from reachflow_ur.link import LinkLost, import_ur_rtde, port_open
from reachflow_ur.options import MIN_SLIDER_FRACTION
from reachflow_ur.rtde_state import (
    E_SERIES_MAJOR_VERSION,
    PAUSED,
    PAUSING,
    PLAYING,
    RESUMING,
    RTDE_PORT,
    RtdeSample,
)

Warn = Callable[[str], None]

_VERSION = re.compile(r"(\d+)\.(\d+)\.(\d+)")
SLIDER_TOLERANCE = 0.005


def polyscope_major(reply: str) -> int | None:
    """``URSoftware 5.11.1.108318 (Jul 06 2021)`` -> 5; None when there is no version."""
    match = _VERSION.search(reply)
    return int(match.group(1)) if match else None


class DashboardBrake:
    """Pause and play the pendant program through the Dashboard server.

    ``pause_on_link_loss``: when the RTDE stream stops while the Dashboard connection is
    still up, pause the playing program through it (the option of the same name); the
    program then resumes only once fresh state shows it paused by reachflow.
    """

    name = "pause"
    done_text = "paused by reachflow"
    no_effect_hint = "is a program loaded and playing, and is the robot in Remote Control?"

    def __init__(
        self,
        host: str,
        port: int,
        *,
        warn: Warn,
        timeout_s: float,
        pause_on_link_loss: bool = True,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.client = DashboardClient(host, port, timeout_s)
        self._pause_on_link_loss = pause_on_link_loss
        self._warn = warn
        self._timeout_s = timeout_s
        self._clock = clock
        self.polyscope_major: int | None = None

    def connect(self) -> None:
        """Connect and check, on e-Series, that it accepts commands (Remote Control)."""
        try:
            self._connect()
        except DashboardError as exc:
            raise ComponentError(str(exc)) from None

    def _connect(self) -> None:
        self.client.connect()
        self.polyscope_major = polyscope_major(self.client.request("PolyscopeVersion"))
        if self.polyscope_major is not None and self.polyscope_major >= E_SERIES_MAJOR_VERSION:
            answer = self.client.request("is in remote control").lower()
            if "false" in answer:  # PolyScope < 5.6 answers "could not understand": no check
                self.client.close()
                raise DashboardError(
                    f"the robot at {self.client.host} is in Local control, so the Dashboard "
                    f"server will not pause or play its program: {REMOTE_CONTROL_ADVICE}"
                )

    def check_state(self, sample: RtdeSample) -> None:
        """Nothing to check: the Dashboard works whatever the program does."""

    def apply(self) -> None:
        self._send("pause")

    def release(self) -> None:
        self._send("play")

    def engaged(self, sample: RtdeSample) -> bool:
        return sample.runtime_state in (PAUSING, PAUSED)

    def released(self, sample: RtdeSample) -> bool:
        return sample.runtime_state in (PLAYING, RESUMING)

    def service(self) -> None:
        """Collect replies; a refusal for lack of Remote Control makes the robot lost."""
        try:
            replies = self.client.replies()
        except DashboardError as exc:
            raise LinkLost(str(exc)) from None
        for reply in replies:
            expected = {"pause": PAUSE_OK, "play": PLAY_OK}.get(reply.command)
            if expected is None or reply.text == expected:
                continue
            if is_remote_control_refusal(reply.text):
                raise LinkLost(refusal_message(reply.command, reply.text))
            self._warn(refusal_message(reply.command, reply.text))
        oldest = self.client.oldest_unanswered()
        if oldest is not None and self._clock() - oldest > self._timeout_s:
            raise LinkLost(
                f"the Dashboard server did not answer within {self._timeout_s:g} s"
            )

    def pause_on_link_loss(self) -> bool:
        return self._pause_on_link_loss and self.client.connected

    def restore(self) -> None:
        try:
            self._connect()
        except DashboardError as exc:
            raise LinkLost(str(exc)) from None

    def close(self) -> None:
        self.client.close()

    def _send(self, command: str) -> None:
        try:
            self.client.send(command)
        except DashboardError as exc:
            raise LinkLost(str(exc)) from None


def ur_rtde_io(host: str) -> Any:
    """The production slider link; the port is probed first (ur_rtde's connect waits for
    the operating system's TCP timeout, minutes, on an unreachable host)."""
    if not port_open(host, RTDE_PORT, 2.0):
        raise RuntimeError(f"Could not connect to {host}:{RTDE_PORT}")
    return import_ur_rtde("rtde_io").RTDEIOInterface(host)


class SliderBrake:
    """Turn the speed slider down to ``slow_fraction`` and back, over RTDE."""

    name = "slow down"
    done_text = "slowed down by reachflow (speed slider)"
    no_effect_hint = (
        "the speed slider did not follow: is it controlled by another RTDE client (an RTDE "
        "IO or control interface, or a fieldbus adapter)?"
    )

    def __init__(
        self,
        host: str,
        *,
        slow_fraction: float,
        resume_fraction: float | None,
        factory: Callable[[str], Any] | None = None,
    ) -> None:
        self.host = host
        self.slow_fraction = max(slow_fraction, MIN_SLIDER_FRACTION)
        self.resume_fraction = resume_fraction
        self._factory = factory or ur_rtde_io
        self._io: Any = None

    def connect(self) -> None:
        try:
            self._io = self._factory(self.host)
        except RuntimeError as exc:
            raise ComponentError(self._describe(exc)) from None

    def check_state(self, sample: RtdeSample) -> None:
        """Decide the fraction to return to: the slider as the operator left it."""
        if self.resume_fraction is None:
            self.resume_fraction = sample.speed_fraction
        if self.resume_fraction <= self.slow_fraction + SLIDER_TOLERANCE:
            raise ComponentError(
                f"the speed slider is at {100 * self.resume_fraction:.0f} %, no faster than "
                f"slow_fraction ({100 * self.slow_fraction:.0f} %): set it on the pendant to "
                "the normal speed, or give `resume_fraction:`"
            )

    def apply(self) -> None:
        self._set(self.slow_fraction)

    def release(self) -> None:
        assert self.resume_fraction is not None
        self._set(self.resume_fraction)

    def engaged(self, sample: RtdeSample) -> bool:
        return sample.speed_fraction <= self.slow_fraction + SLIDER_TOLERANCE

    def released(self, sample: RtdeSample) -> bool:
        assert self.resume_fraction is not None
        return sample.speed_fraction >= self.resume_fraction - SLIDER_TOLERANCE

    def service(self) -> None:
        """Nothing arrives on the IO link; the receive link's liveness covers it."""

    def pause_on_link_loss(self) -> bool:
        return False  # the slider shares the RTDE port that just went silent

    def restore(self) -> None:
        if self._io is None:
            self.connect()
            return
        try:
            self._io.disconnect()
            self._io.reconnect()
        except RuntimeError as exc:
            raise LinkLost(self._describe(exc)) from None

    def close(self) -> None:
        io, self._io = self._io, None
        if io is not None:
            with contextlib.suppress(RuntimeError):
                io.disconnect()

    def _set(self, fraction: float) -> None:
        fraction = max(fraction, MIN_SLIDER_FRACTION)  # never 0.0
        if self._io is None:
            raise LinkLost("the RTDE IO link is not connected")
        try:
            ok = self._io.setSpeedSlider(fraction)
        except RuntimeError as exc:
            raise LinkLost(f"the RTDE IO link failed: {exc}") from None
        if not ok:
            raise LinkLost("the controller did not take the speed slider command")

    def _describe(self, exc: Exception) -> str:
        text = " ".join(str(exc).split())
        if "in use" in text.lower():
            return (
                f"the speed slider of {self.host} is controlled by another RTDE client "
                "(another reachflow, an RTDE IO or control interface, or a fieldbus adapter "
                "such as EtherNet/IP, PROFINET or MODBUS): only one client may own it; close "
                "that client, or use `mode: supervise`"
            )
        return f"cannot open the RTDE IO interface of {self.host}: {text}"
