"""``reachflow publish WORKCELL``: the workcell's sensing stream, on a Zenoh key.

What runs is what ``reachflow record`` reads from: the sensor, and for a frame source
its pose model and the localizer (``open_hand_stream``, shared with ``record``, ``run``
and ``teach areas``), so a sample here is the sample the tracker would get in one
process. No tracker, prediction or robot runs here: they run where the samples are
received (``sensor: {type: zenoh}``).

Order of work: open the sensor first (so a missing file or device fails at once), then
wait up to ``--wait-subscriber`` seconds for a subscriber to match the key, then stream
every sample, reliably and blocking on congestion, so a replay over Zenoh loses no
sample, and an end-of-stream marker last (also after Ctrl-C or an error).
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path
from typing import Any

from reachflow.api import (
    ComponentError,
    SimulatedClock,
    WorkcellInvalid,
    check_workcell,
    open_hand_stream,
)
from reachflow_zenoh.sensor import default_key
from reachflow_zenoh.transport import LOCATOR_HELP, Endpoints, check_locators, open_session
from reachflow_zenoh.wire import encode_end, encode_sample

DEFAULT_WAIT_S = 10.0
LINGER_S = 0.2
"""Time left to the session, after the end marker, to flush it before closing."""


def add_publish_command(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "publish",
        help="run a workcell's sensing stream (sensor, pose model, localizer) and publish "
        "its hand samples on Zenoh",
        description="Run only the workcell's sensing stream, what `reachflow record` "
        "reads (sensor -> pose model -> localizer), and publish every hand sample on a "
        "Zenoh key, then an end-of-stream marker. A run with `sensor: {type: zenoh}` "
        "receives them. It waits for a subscriber before the first sample.",
    )
    p.add_argument("workcell", type=Path, help="the workcell YAML whose sensor to run")
    p.add_argument("--key", help="the key to publish on (default: reachflow/<workcell name>/hand)")
    p.add_argument("--listen", action="append", default=[], metavar="ENDPOINT",
                   help=f"listen on this endpoint (repeatable): {LOCATOR_HELP}")
    p.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                   help="connect to this endpoint, a receiver's or a router's (repeatable)")
    p.add_argument("--wait-subscriber", type=float, default=DEFAULT_WAIT_S, metavar="S",
                   help="seconds to wait for a subscriber before the first sample; "
                   "fails when none matches")
    p.add_argument("--zenoh-config", type=Path, metavar="FILE",
                   help="a Zenoh JSON5 configuration file (TLS, access control)")
    p.add_argument("--multicast-scouting", action="store_true",
                   help="find peers by UDP multicast (off by default)")
    p.set_defaults(func=cmd_publish)


def cmd_publish(args: argparse.Namespace) -> int:
    """The command: errors a user can fix are raised as the CLI's one-line kinds."""
    check_locators(args.listen, "--listen")
    check_locators(args.connect, "--connect")
    if args.wait_subscriber <= 0:
        raise ComponentError(f"--wait-subscriber {args.wait_subscriber:g}: give seconds > 0")
    result = check_workcell(args.workcell, args.host)
    if result.workcell is None:
        raise WorkcellInvalid(result.diagnostics)
    for diagnostic in result.diagnostics:
        print(diagnostic.format(), file=sys.stderr)
    workcell = result.workcell
    key = args.key or default_key(workcell.name)
    endpoints = Endpoints(
        listen=tuple(args.listen),
        connect=tuple(args.connect),
        multicast_scouting=args.multicast_scouting,
        config_file=args.zenoh_config,
    )
    published = publish(workcell, args.host, key, endpoints, args.wait_subscriber)
    print(f"published {published.samples} samples on {key} ({published.ended_by})")
    return 130 if published.ended_by == "interrupted" else 0


class Published:
    """What a publish did: samples sent and why it stopped."""

    def __init__(self) -> None:
        self.samples = 0
        self.ended_by = "data ended"
        self.last_t: float | None = None


def publish(
    workcell: Any, host: Any, key: str, endpoints: Endpoints, wait_subscriber_s: float,
    say: Any = None,
) -> Published:
    """Stream ``workcell``'s hand samples on ``key``; see the module docstring."""
    import zenoh

    say = say or _say
    if any(c in key for c in "*$?#") or key.startswith("/") or key.endswith("/"):
        raise ComponentError(f"--key {key!r}: a key to publish on has no wildcards (* $ ? #) "
                             "and no leading or trailing /")
    result = Published()
    session = open_session(endpoints, f"publish on {key}")
    try:
        publisher = session.declare_publisher(
            key,
            congestion_control=zenoh.CongestionControl.BLOCK,
            reliability=zenoh.Reliability.RELIABLE,
        )

        def on_event(event: dict[str, Any]) -> None:
            if event.get("type") in ("sensor", "warning"):
                say(f"{event['type']}: {event.get('status', '')} {event.get('message', '')}")

        with open_hand_stream(workcell, host, on_event) as (stream, clock):
            clock_name = "simulated" if isinstance(clock, SimulatedClock) else "wall"
            _wait_for_subscriber(publisher, key, endpoints, wait_subscriber_s)
            try:
                for sample in stream.samples():
                    if sample is None:  # a live sensor is quiet: its timers still run
                        clock.advance_to(clock.now())
                        continue
                    clock.advance_to(sample.t)  # paces a realtime replay
                    publisher.put(encode_sample(sample, result.samples, clock_name))
                    result.samples += 1
                    result.last_t = sample.t
            except KeyboardInterrupt:
                result.ended_by = "interrupted"
            except BaseException:
                result.ended_by = "error"
                raise
            finally:
                publisher.put(
                    encode_end(result.last_t, result.samples, clock_name, result.ended_by)
                )
                time.sleep(LINGER_S)
    finally:
        session.close()
    return result


def _wait_for_subscriber(publisher: Any, key: str, endpoints: Endpoints, wait_s: float) -> None:
    """Block until a subscriber matches ``key``; a clear error when none does in time."""
    matched = threading.Event()
    listener = publisher.declare_matching_listener(
        lambda status: matched.set() if status.matching else None
    )
    try:
        if publisher.matching_status.matching or matched.wait(wait_s):
            return
    finally:
        listener.undeclare()
    raise ComponentError(
        f"no subscriber matched {key} within {wait_s:g} s ({endpoints.describe()}): start "
        f"the receiving run (sensor: {{type: zenoh, key: {key}, ...}}) with connect: or "
        "listen: pointing at this side's endpoints, or give --wait-subscriber more time"
    )


def _say(line: str) -> None:
    print(f"publish: {line}", file=sys.stderr, flush=True)
