"""Shared fixtures of the ur plugin's tests.

Tests that start the fake UR controller use fixed ports (ur_rtde always connects to
30004), so they carry ``pytest.mark.xdist_group("ur-fake-controller")`` (pytest-xdist's
``--dist loadgroup`` then runs them in one worker, one after another), and the fake
itself takes a machine-wide lock and waits for the ports to be free.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from reachflow_ur.fake.process import FakeController


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "xdist_group(name): run in the same pytest-xdist worker as the group"
    )


@pytest.fixture
def fake_controller() -> Iterator[list[FakeController]]:
    """Start fakes with ``start_fake(config)`` (see ur_test_support); all stop at the end."""
    started: list[FakeController] = []
    yield started
    for fake in started:
        fake.stop()
