"""``reachflow monitor`` with two workcells publishing at once: the API, a real headless
Chromium (Debian's, driven by playwright), bad messages, and the token off loopback."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from zenoh_testing import (
    bench,
    environ,
    finish,
    free_port,
    locator,
    matched_publisher,
    monitor_url,
    read_url,
    session,
    start,
    stop,
    variant,
    wait_until,
)

CHROMIUM = Path("/usr/bin/chromium")


@pytest.fixture(scope="module")
def line(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """A monitor, and two workcells that ran at the same time with the zenoh output."""
    folder = tmp_path_factory.mktemp("line")
    workcell = bench(folder, reaches=3)
    port = free_port()
    monitor = start("monitor", "--listen", locator(port), "--http", "127.0.0.1:0", env=environ())
    url = monitor_url(monitor)
    output = f'  - {{type: zenoh, connect: ["{locator(port)}"], wait_subscriber_s: 30}}'
    runs = [
        start("run", str(variant(workcell, f"{name}.yaml", workcell_name=name, outputs=output)))
        for name in ("cell-a", "cell-b")
    ]
    for run in runs:
        code, _, err = finish(run)
        assert code == 0, err
    yield url, port
    stop(monitor)


def state(url: str) -> dict[str, Any]:
    code, body = read_url(f"{url}/api/state")
    assert code == 200
    return json.loads(body)


def test_api_state_shows_both_workcells(line: Any) -> None:
    url, _ = line
    both = wait_until(
        lambda: (s := state(url)["workcells"]).keys() >= {"cell-a", "cell-b"}
        and all(s[n]["summary"] for n in ("cell-a", "cell-b")) and s,
        "both workcells' summaries in /api/state",
    )
    for name in ("cell-a", "cell-b"):
        card = both[name]
        assert {"robot", "prediction", "area", "summary", "last_event_t"} <= card.keys()
        assert card["summary"]["ended_by"] == "data ended"
        assert card["robot"]["state"] in ("idle", "paused", "stopping", "moving", "waiting")
        assert card["last_event_t"] == pytest.approx(card["summary"]["duration_s"], abs=0.01)
        assert set(card["areas"]) == {"N", "QC1", "QC2"}
        assert card["track"]


def test_malformed_and_oversized_messages_are_counted_and_ignored(line: Any) -> None:
    url, port = line
    zsession = session(connect=[locator(port)])
    try:
        with matched_publisher(zsession, "reachflow/cell-a/events/robot") as publisher:
            before = state(url)["workcells"]["cell-a"]
            publisher.put(b"{not json")
            publisher.put(json.dumps({"type": "area", "t": 1.0}).encode())  # wrong key
            publisher.put(json.dumps([1, 2, 3]).encode())
            publisher.put(b" " * (2 * 1024 * 1024))
            publisher.put(json.dumps({"type": "robot", "t": "soon"}).encode())

            def counted() -> dict[str, int] | None:
                counters = json.loads(read_url(f"{url}/api/counters")[1])
                return counters if counters["malformed"] >= 4 and counters["oversized"] else None

            counters = wait_until(counted, "the monitor counting the bad messages")
    finally:
        zsession.close()
    assert counters["malformed"] == 4 and counters["oversized"] == 1
    assert state(url)["workcells"]["cell-a"] == before


def test_the_page_in_chromium_shows_both_cards_and_updates_on_a_new_event(line: Any) -> None:
    from playwright.sync_api import expect, sync_playwright

    assert CHROMIUM.exists(), "Debian's chromium is missing: run plugins/zenoh/system-deps.sh"

    url, port = line
    wait_until(lambda: len(state(url)["workcells"]) >= 2, "two workcells")
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=str(CHROMIUM), args=["--no-sandbox", "--disable-gpu"]
        )
        try:
            page = browser.new_page()
            page.goto(f"{url}/")
            for name in ("cell-a", "cell-b"):
                card = page.locator(f'section[data-workcell="{name}"]')
                expect(card).to_be_visible(timeout=30_000)
                expect(card.locator('[data-field="summary"]')).to_contain_text("data ended")
                expect(card.locator("svg circle[data-area]")).to_have_count(3)
            zsession = session(connect=[locator(port)])
            try:
                with matched_publisher(zsession, "reachflow/cell-b/events/robot") as publisher:
                    event = {"t": 99.5, "type": "robot", "state": "paused", "target": "qc2_in",
                             "reason": "predicted reach to QC2 (marker 7731)", "motion": None}
                    publisher.put(json.dumps(event).encode())
                    card = page.locator('section[data-workcell="cell-b"]')
                    expect(card.locator('[data-field="hold-reason"]')).to_have_text(
                        "predicted reach to QC2 (marker 7731)", timeout=30_000
                    )
                    expect(card.locator('[data-field="robot-state"]')).to_have_text("paused")
                    expect(card.locator('[data-field="last-event-t"]')).to_have_text("99.50")
            finally:
                zsession.close()
            other = page.locator('section[data-workcell="cell-a"] [data-field="hold-reason"]')
            expect(other).not_to_contain_text("marker 7731")
        finally:
            browser.close()


def test_beyond_loopback_the_monitor_needs_a_token_and_then_requires_it() -> None:
    code, _, err = finish(start("monitor", "--http", "0.0.0.0:0", "--listen",
                                locator(free_port())))
    assert code != 0
    assert "--http 0.0.0.0:0" in err and "--token" in err and "Traceback" not in err

    monitor = start("monitor", "--http", "0.0.0.0:0", "--listen", locator(free_port()),
                    env={**environ(), "REACHFLOW_MONITOR_TOKEN": "s3cret"})
    try:
        url = monitor_url(monitor).replace("0.0.0.0", "127.0.0.1")
        for path in ("/", "/api/state", "/api/events"):
            assert read_url(url + path)[0] == 401
            assert read_url(url + path + "?token=wrong")[0] == 401
        assert read_url(url + "/api/state", token="s3cret") == (200, b'{"workcells":{}}')
        code, body = read_url(url + "/?token=s3cret")
        assert code == 200 and b"reachflow monitor" in body
        assert b"http://" not in body.replace(b"http://www.w3.org/2000/svg", b"")  # no CDN
    finally:
        stop(monitor)
