"""Fixtures for the CAN output tests (helpers live in ``can_testing``)."""

from __future__ import annotations

import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import can
import pytest
from can_testing import Harness


@pytest.fixture
def channel() -> str:
    """A virtual channel of its own, so tests cannot hear each other."""
    return f"reachflow-can-test-{uuid.uuid4().hex[:8]}"


@pytest.fixture
def receiver(channel: str) -> Iterator[can.BusABC]:
    bus = can.Bus(interface="virtual", channel=channel, ignore_config=True)
    yield bus
    bus.shutdown()


@pytest.fixture
def harness(tmp_path: Path, channel: str) -> Iterator[Callable[..., Harness]]:
    """``harness(**options)``: an output on the test's virtual channel, closed afterwards."""
    made: list[Harness] = []

    def make(**options: Any) -> Harness:
        options = {"interface": "virtual", "channel": channel, **options}
        h = Harness(tmp_path, options)
        made.append(h)
        return h

    yield make
    for h in made:
        h.output.close()
