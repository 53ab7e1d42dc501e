"""The Dashboard client: banner, pipelined replies, failures as one-line errors."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable, Iterator

import pytest
from reachflow_ur.brakes import polyscope_major
from reachflow_ur.dashboard import (
    DashboardClient,
    DashboardClosed,
    DashboardError,
    is_remote_control_refusal,
    refusal_message,
)

BANNER = "Connected: Universal Robots Dashboard Server"


class LineServer:
    """A one-connection text server on an ephemeral loopback port (no fixed ports here)."""

    def __init__(self, answer: Callable[[str], str | None], banner: str = BANNER) -> None:
        self.answer = answer
        self.banner = banner
        self.received: list[str] = []
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        conn, _ = self.listener.accept()
        with conn:
            conn.sendall(f"{self.banner}\n".encode())
            stream = conn.makefile("r", encoding="utf-8")
            for line in stream:
                self.received.append(line.strip())
                reply = self.answer(line.strip())
                if reply is None:
                    return  # hang up
                conn.sendall(f"{reply}\n".encode())

    def close(self) -> None:
        self.listener.close()


@pytest.fixture
def serve() -> Iterator[Callable[..., LineServer]]:
    servers: list[LineServer] = []

    def make(answer: Callable[[str], str | None], **kwargs: str) -> LineServer:
        servers.append(LineServer(answer, **kwargs))
        return servers[-1]

    yield make
    for server in servers:
        server.close()


def wait_replies(client: DashboardClient, count: int, timeout_s: float = 2.0) -> list:
    got: list = []
    deadline = time.monotonic() + timeout_s
    while len(got) < count and time.monotonic() < deadline:
        got += client.replies()
        time.sleep(0.001)
    return got


def test_replies_are_matched_to_commands_in_order(serve) -> None:
    answers = {"pause": "Pausing program", "play": "Starting program"}
    server = serve(lambda line: answers.get(line, f"could not understand: '{line}'"))
    client = DashboardClient("127.0.0.1", server.port, timeout_s=1.0)
    assert client.connect() == BANNER
    client.send("pause")
    client.send("play")
    client.send("bogus")
    replies = wait_replies(client, 3)
    assert [(r.command, r.text) for r in replies] == [
        ("pause", "Pausing program"),
        ("play", "Starting program"),
        ("bogus", "could not understand: 'bogus'"),
    ]
    assert client.oldest_unanswered() is None
    client.close()


def test_send_does_not_wait_for_the_reply(serve) -> None:
    release = threading.Event()

    def slow(line: str) -> str:
        release.wait(2.0)
        return "Pausing program"

    server = serve(slow)
    client = DashboardClient("127.0.0.1", server.port, timeout_s=1.0)
    client.connect()
    started = time.monotonic()
    client.send("pause")
    assert time.monotonic() - started < 0.05
    assert client.replies() == []
    assert client.oldest_unanswered() is not None
    release.set()
    assert [r.text for r in wait_replies(client, 1)] == ["Pausing program"]
    client.close()


def test_request_waits_for_its_own_reply(serve) -> None:
    server = serve(lambda line: "URSoftware 5.11.1.108318 (Jul 06 2021)")
    client = DashboardClient("127.0.0.1", server.port, timeout_s=1.0)
    client.connect()
    assert polyscope_major(client.request("PolyscopeVersion")) == 5
    client.close()


def test_a_server_that_hangs_up_gives_a_closed_error(serve) -> None:
    server = serve(lambda line: None)
    client = DashboardClient("127.0.0.1", server.port, timeout_s=1.0)
    client.connect()
    client.send("pause")
    with pytest.raises(DashboardClosed):
        for _ in range(200):
            client.replies()
            time.sleep(0.005)
    assert not client.connected


def test_something_else_on_the_port_is_refused_by_its_banner(serve) -> None:
    server = serve(lambda line: "", banner="SSH-2.0-OpenSSH_9.2")
    client = DashboardClient("127.0.0.1", server.port, timeout_s=1.0)
    with pytest.raises(DashboardError, match="not the UR Dashboard server banner"):
        client.connect()


def test_a_10_kb_banner_is_not_echoed_whole(serve) -> None:
    server = serve(lambda line: "", banner="HTTP/1.1 200 OK " + "x" * 10_000)
    client = DashboardClient("127.0.0.1", server.port, timeout_s=1.0)
    with pytest.raises(DashboardError) as info:
        client.connect()
    message = str(info.value)
    assert "not the UR Dashboard server banner" in message
    assert len(message) < 300 and "(10,016 characters)" in message


def test_nothing_listening_is_one_line_with_advice() -> None:
    with socket.create_server(("127.0.0.1", 0)) as probe:
        port = probe.getsockname()[1]  # free again once closed
    client = DashboardClient("127.0.0.1", port, timeout_s=0.5)
    with pytest.raises(DashboardError) as info:
        client.connect()
    assert "cannot reach the Dashboard server" in str(info.value)
    assert "\n" not in str(info.value)


def test_remote_control_refusals_tell_the_user_what_to_switch() -> None:
    assert is_remote_control_refusal("Not in remote control")
    assert not is_remote_control_refusal("Failed to execute: pause")
    message = refusal_message("pause", "Not in remote control")
    assert "Remote Control" in message and "pendant" in message
    assert "Remote Control" not in refusal_message("pause", "Failed to execute: pause")


def test_polyscope_versions() -> None:
    assert polyscope_major("URSoftware 3.15.7.106331 (Sep 14 2021)") == 3
    assert polyscope_major("could not understand: 'PolyscopeVersion'") is None
