"""Options the ``zenoh`` sensor and output share: where their session listens and
connects, whether it may scout, and a Zenoh configuration file for TLS and access
control."""

from __future__ import annotations

from reachflow.api import Settings, option
from reachflow_zenoh.transport import LOCATOR_HELP, LOCATOR_PATTERN

KEY_CHUNK_FORBIDDEN = "*$?#"
"""Characters a Zenoh key expression reserves for wildcards and verbatim chunks."""
KEY_PATTERN = r"^[^*$?#/\s]([^*$?#\s]*[^*$?#/\s])?$"
"""A concrete key: no wildcard, no leading or trailing ``/``, no whitespace."""


class ZenohSettings(Settings):
    listen: tuple[str, ...] = option(
        (),
        pattern=LOCATOR_PATTERN,
        description=f"Endpoints this session listens on: {LOCATOR_HELP}.",
        default_text="none",
    )
    connect: tuple[str, ...] = option(
        (),
        pattern=LOCATOR_PATTERN,
        description="Endpoints this session connects to (a publisher's or a router's "
        "listen endpoint), retried in the background until they answer.",
        default_text="none",
    )
    multicast_scouting: bool = option(
        False,
        description="Find peers by UDP multicast. Off by default, so only the endpoints "
        "given here are used, on a test machine and on a factory network alike.",
    )
    zenoh_config: str | None = option(
        None,
        min_length=1,
        description="A Zenoh JSON5 configuration file (TLS certificates, access control, "
        "a router's address), relative to the workcell file; listen and connect are "
        "added to it. docs/deployment.md shows one.",
        default_text="none",
    )
