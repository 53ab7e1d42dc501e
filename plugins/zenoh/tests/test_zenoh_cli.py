"""Mistakes end in one clear line, never a traceback; a receiving run survives bad
messages on its key."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest
from zenoh_testing import (
    DATA,
    events,
    finish,
    free_port,
    locator,
    matched_publisher,
    session,
    start,
    summary,
    variant,
)

from reachflow.cli import main


@pytest.fixture
def workcell(tmp_path: Path) -> Path:
    path = tmp_path / "bench.yaml"
    path.write_text((DATA / "bench.yaml").read_text())
    (tmp_path / "session.csv").write_text("t,x,y,z\n0.0,0.3,0.0,0.8\n0.1,0.3,0.0,0.8\n")
    return path


def failed(*args: str) -> str:
    """Run the command in this process (no interpreter to start): it must fail in one
    line, without a traceback."""
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = main(list(args))
    err = stderr.getvalue()
    assert code != 0
    assert "Traceback" not in err
    assert err.startswith(("reachflow: error:", "/"))  # a message, or FILE:LINE:COL: ...
    return err


def test_publish_without_a_subscriber_fails_clearly(workcell: Path) -> None:
    err = failed("publish", str(workcell), "--listen", locator(free_port()),
                 "--wait-subscriber", "0.3")
    assert "no subscriber matched reachflow/zenoh-bench/hand within 0.3 s" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--listen", "127.0.0.1:7447"], "--listen '127.0.0.1:7447': not a Zenoh locator"),
        (["--key", "reachflow/*/hand"], "has no wildcards"),
        (["--wait-subscriber", "0"], "--wait-subscriber 0: give seconds > 0"),
    ],
)
def test_publish_refuses_bad_flags(workcell: Path, args: list[str], message: str) -> None:
    assert message in failed("publish", str(workcell), *args)


def test_a_bad_endpoint_in_the_workcell_is_a_located_error(workcell: Path) -> None:
    receiver = variant(workcell, "bad.yaml", sensor='{type: zenoh, connect: ["7447"]}')
    err = failed("validate", str(receiver))
    assert "bad.yaml:" in err and "sensor.connect" in err


def test_a_workcell_name_that_cannot_be_a_key_is_a_located_error(workcell: Path) -> None:
    named = variant(workcell, "spaced.yaml", workcell_name='"qc bench"',
                    outputs="  - {type: zenoh}")
    err = failed("validate", str(named))
    assert "spaced.yaml:" in err and "name: 'qc bench' cannot be part of a Zenoh key" in err


def test_a_receiver_without_a_publisher_says_what_to_start(workcell: Path) -> None:
    receiver = variant(
        workcell, "lonely.yaml",
        sensor=f'{{type: zenoh, listen: ["{locator(free_port())}"], wait_s: 0.3}}',
    )
    err = failed("run", str(receiver))
    assert "no message on reachflow/zenoh-bench/hand within wait_s=0.3 s" in err
    assert "reachflow publish" in err


@pytest.mark.parametrize(("args", "message"), [
    (["--http", "localhost"], "--http 'localhost': give HOST:PORT"),
    (["--connect", "nowhere"], "--connect 'nowhere': not a Zenoh locator"),
])
def test_monitor_refuses_bad_flags(args: list[str], message: str) -> None:
    assert message in failed("monitor", *args)


def test_the_receiving_run_counts_and_ignores_malformed_messages(workcell: Path) -> None:
    port = free_port()
    sensor = f'{{type: zenoh, listen: ["{locator(port)}"]}}'
    receiver = variant(workcell, "recv.yaml", sensor=sensor)
    log = workcell.with_name("recv.jsonl")
    run = start("run", str(receiver), "--events", str(log))
    zsession = session(connect=[locator(port)])
    try:
        with matched_publisher(zsession, "reachflow/zenoh-bench/hand") as publisher:
            good = [{"t": 5.0 + i / 30, "position": [0.3, 0.0, 0.8], "confidence": 1.0,
                     "seq": i, "clock": "simulated"} for i in range(30)]
            publisher.put(b"\xff\xfe not json")
            for i, sample in enumerate(good):
                publisher.put(json.dumps(sample).encode())
                if i == 10:
                    publisher.put(b"{" * 70_000)  # oversized
                    publisher.put(json.dumps({"t": 1, "position": [1, 2]}).encode())
            publisher.put(json.dumps({"end": True, "t": good[-1]["t"], "samples": 30,
                                      "clock": "simulated"}).encode())
            code, _, err = finish(run)
    finally:
        zsession.close()
    assert code == 0, err
    end = summary(log)
    assert end["zenoh_malformed"] == 3 and end["zenoh_samples"] == 30 == end["samples"]
    assert end["duration_s"] == pytest.approx(29 / 30, abs=1e-3)  # clock followed t from 5.0
    (warning,) = events(log, ("warning",))
    assert "malformed" in warning["message"]
    (area,) = events(log, ("area",))
    assert area["area"] == "N" and area["t"] == pytest.approx(5.0)


def test_the_documented_tls_and_acl_config_parses() -> None:
    import zenoh

    zenoh.Config.from_file(str(Path(__file__).parents[1] / "examples" / "robot-pc.json5"))


def test_a_zenoh_config_file_named_in_the_workcell_is_used(workcell: Path) -> None:
    port = free_port()
    config = workcell.with_name("site.json5")
    config.write_text(
        '// the endpoint comes from this file only\n'
        f'{{ mode: "peer", listen: {{ endpoints: ["{locator(port)}"] }} }}\n'
    )
    receiver = variant(workcell, "site.yaml", sensor="{type: zenoh, zenoh_config: site.json5}")
    log = workcell.with_name("site.jsonl")
    run = start("run", str(receiver), "--events", str(log))
    code, _, err = finish(start("publish", str(workcell), "--connect", locator(port)))
    assert code == 0, err
    code, _, err = finish(run)
    assert code == 0, err
    assert summary(log)["zenoh_samples"] == 2


def test_a_missing_zenoh_config_file_is_a_clear_error(workcell: Path) -> None:
    receiver = variant(workcell, "nofile.yaml", sensor="{type: zenoh, zenoh_config: no.json5}")
    err = failed("run", str(receiver))
    assert "zenoh_config" in err and "no.json5: no such file" in err
