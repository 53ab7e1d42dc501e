"""Speed scaling in ``supervise`` mode: the RTDE speed slider, owned only while it is used.

The distance guard (and slowing on predicted reaches) asks the robot to run at a
fraction of its speed (``Robot.set_speed_scale``). On a UR that is the speed slider,
set over RTDE (``RTDEIOInterface.setSpeedSlider``); the controller ramps its speed
scaling to it, so a change mid-move is smooth, and the program keeps running. The scale
is relative to the slider as the operator left it when reachflow connected: scale 1
gives that back. Only one RTDE client may own the slider, so the IO link is opened on
the first scale change, not at start: a supervise run that never scales leaves the
slider to whoever else uses it. ``slow`` mode owns the slider for its brake; a scale
there is refused with a clear message.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

from reachflow.api import ComponentError
from reachflow_ur.brakes import ur_rtde_io
from reachflow_ur.link import LinkLost
from reachflow_ur.options import MIN_SLIDER_FRACTION


class SpeedSlider:
    """The speed slider as ``operator setting × scale``, over its own RTDE IO link."""

    def __init__(self, host: str, *, factory: Callable[[str], Any] | None = None) -> None:
        self.host = host
        self._factory = factory or ur_rtde_io
        self._io: Any = None
        self.base: float | None = None
        """The slider as the operator left it (set from the first RTDE sample)."""
        self.scale = 1.0

    def fraction(self, scale: float) -> float:
        """The slider value for ``scale``: never 0, never above the operator's setting."""
        base = 1.0 if self.base is None else self.base
        return max(MIN_SLIDER_FRACTION, base * scale)

    def set(self, scale: float) -> None:
        """Turn the slider to ``scale`` of the operator's setting; LinkLost on failure."""
        if self._io is None:
            self._connect()
        try:
            ok = self._io.setSpeedSlider(self.fraction(scale))
        except RuntimeError as exc:
            raise LinkLost(f"the RTDE IO link failed: {exc}") from None
        if not ok:
            raise LinkLost("the controller did not take the speed slider command")
        self.scale = scale

    def _connect(self) -> None:
        try:
            self._io = self._factory(self.host)
        except RuntimeError as exc:
            text = " ".join(str(exc).split())
            if "in use" in text.lower():
                raise ComponentError(
                    f"cannot scale the speed of {self.host}: its speed slider is controlled "
                    "by another RTDE client (an RTDE IO or control interface, or a fieldbus "
                    "adapter); only one client may own it"
                ) from None
            raise ComponentError(
                f"cannot open the RTDE IO interface of {self.host} to scale its speed: {text}"
            ) from None

    @property
    def connected(self) -> bool:
        return self._io is not None

    def restore(self) -> None:
        """After a link loss (background thread): reconnect if it was in use."""
        if self._io is None:
            return
        try:
            self._io.disconnect()
            self._io.reconnect()
        except RuntimeError as exc:
            raise LinkLost(f"the RTDE IO link of {self.host}: {exc}") from None

    def close(self) -> None:
        io, self._io = self._io, None
        if io is not None:
            with contextlib.suppress(RuntimeError):
                io.disconnect()
