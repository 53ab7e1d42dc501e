"""Link liveness by the RTDE timestamp, and reconnecting with backoff."""

from __future__ import annotations

import time

import pytest
from reachflow_ur.link import LinkLost, Liveness, RtdeReceiver
from reachflow_ur.reconnect import Reconnector
from ur_test_support import HOME


class StubReceive:
    """Stands in for RTDEReceiveInterface; the test moves ``timestamp`` by hand."""

    def __init__(self) -> None:
        self.timestamp = 10.0
        self.fail: Exception | None = None
        self.connected = True

    def getTimestamp(self) -> float:
        if self.fail is not None:
            raise self.fail
        return self.timestamp

    def getActualQ(self) -> list[float]:
        return list(HOME)

    def getActualQd(self) -> list[float]:
        return [0.0] * 6

    def getRuntimeState(self) -> int:
        return 2

    def getSafetyMode(self) -> int:
        return 1

    def getTargetSpeedFraction(self) -> float:
        return 0.7

    def getOutputIntRegister(self, index: int) -> int:
        return index * 10

    def isConnected(self) -> bool:
        return self.connected

    def disconnect(self) -> None:
        pass

    def reconnect(self) -> bool:
        return True


class FakeTime:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def receiver(stub: StubReceive, wall: FakeTime, register: int | None = None) -> RtdeReceiver:
    r = RtdeReceiver("127.0.0.1", frequency=125.0, target_register=register, timeout_s=0.2,
                     factory=lambda *args: stub, clock=wall)
    r.open()
    return r


def test_liveness_counts_a_changed_timestamp_even_when_it_restarts_from_zero() -> None:
    live = Liveness(timeout_s=0.2)
    live.reset(0.0)
    assert live.observe(50.0, 0.1)
    assert live.observe(50.0, 0.25)  # unchanged for 0.15 s: still within the timeout
    assert not live.observe(50.0, 0.31)  # unchanged for 0.21 s
    assert live.observe(0.004, 0.32)  # a restarted controller counts from zero again


def test_a_sample_carries_what_the_recipe_asked_for() -> None:
    stub, wall = StubReceive(), FakeTime()
    r = receiver(stub, wall, register=13)
    s = r.read()
    assert s.q == HOME and s.runtime_state == 2 and s.speed_fraction == 0.7
    assert s.register == 130
    assert r.variables[-1] == "output_int_register_13"


def test_a_silent_controller_is_lost_although_ur_rtde_still_says_connected() -> None:
    stub, wall = StubReceive(), FakeTime()
    r = receiver(stub, wall)
    r.read()
    wall.now += 0.15
    r.read()  # same timestamp, 0.15 s: within the timeout
    wall.now += 0.1
    assert stub.isConnected()
    with pytest.raises(LinkLost, match="no new RTDE data"):
        r.read()
    stub.timestamp += 0.008
    assert r.read().timestamp == pytest.approx(10.008)  # data again: alive again


def test_a_failing_getter_is_a_lost_link() -> None:
    stub, wall = StubReceive(), FakeTime()
    r = receiver(stub, wall)
    stub.fail = RuntimeError("unable to get state data for specified key: timestamp")
    with pytest.raises(LinkLost, match="RTDE link failed"):
        r.read()


def test_connect_errors_become_advice() -> None:
    def refuse(*args):
        raise RuntimeError("Error: Could not connect to: 10.0.0.9 at 30004, verify the IP")

    def old(*args):
        raise RuntimeError("The following variables was not found by the controller: [x]")

    with pytest.raises(LinkLost, match="check `host:`"):
        RtdeReceiver("10.0.0.9", frequency=None, target_register=None, timeout_s=0.2,
                     factory=refuse).open()
    with pytest.raises(LinkLost, match=r"PolyScope 3\.4 or newer"):
        RtdeReceiver("10.0.0.9", frequency=None, target_register=None, timeout_s=0.2,
                     factory=old).open()


def test_reconnector_retries_with_growing_waits_until_restore_succeeds() -> None:
    calls: list[float] = []

    def restore() -> None:
        calls.append(time.monotonic())
        if len(calls) < 3:
            raise LinkLost(f"attempt {len(calls)} refused")

    reconnector = Reconnector(restore, initial_s=0.02, max_s=0.05)
    reconnector.start()
    deadline = time.monotonic() + 2.0
    while not reconnector.done():
        assert time.monotonic() < deadline, "never restored"
        time.sleep(0.005)
    assert len(calls) == 3
    assert reconnector.last_error == "attempt 2 refused"
    assert calls[1] - calls[0] >= 0.02  # waited the first backoff
    assert calls[2] - calls[1] >= 0.04  # then twice as long
    assert not reconnector.done()  # reported once


def test_stopping_the_reconnector_ends_the_retries() -> None:
    attempts: list[int] = []

    def never() -> None:
        attempts.append(1)
        raise LinkLost("still down")

    reconnector = Reconnector(never, initial_s=0.01, max_s=0.01)
    reconnector.start()
    time.sleep(0.05)
    assert reconnector.stop(timeout_s=1.0)
    count = len(attempts)
    time.sleep(0.05)
    assert len(attempts) == count
    assert not reconnector.done()
