"""Zenoh sessions opened the one way every part of this plugin opens them.

Each part (``reachflow publish``, the ``zenoh`` sensor and output, ``reachflow
monitor``) opens a peer session with the endpoints the user named and nothing else:
multicast scouting stays off unless asked for, so a test on one machine and a factory
network behave the same (no session ever wanders onto another line's publishers). TLS
and access control come from a Zenoh configuration file, which is read first; the
endpoints given beside it are added to it (docs/deployment.md shows such a file).

``zenoh`` is imported here, on first use, never when the plugin is loaded.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from reachflow.api import ComponentError

if TYPE_CHECKING:
    import zenoh

LOCATOR_PATTERN = r"^[a-z][a-z0-9-]*/[^\s]+$"
"""A Zenoh locator: ``PROTOCOL/ADDRESS``, such as ``tcp/127.0.0.1:7447``."""
_LOCATOR = re.compile(LOCATOR_PATTERN)

LOCATOR_HELP = (
    "Zenoh locators such as tcp/127.0.0.1:7447 (tcp/0.0.0.0:7447 listens on every "
    "interface; tls/HOST:PORT needs a zenoh_config file with the certificates)"
)


@dataclass(frozen=True)
class Endpoints:
    """Where a session listens and what it connects to, and how it may find peers."""

    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    multicast_scouting: bool = False
    config_file: Path | None = None
    """A Zenoh JSON5 configuration file (TLS, access control), read before the rest."""
    mode: str = "peer"
    extra: dict[str, Any] = field(default_factory=dict)
    """More configuration, as Zenoh keys to JSON values (tests, benchmarks)."""

    def describe(self) -> str:
        parts = [f"listen {' '.join(self.listen)}" if self.listen else "",
                 f"connect {' '.join(self.connect)}" if self.connect else "",
                 f"zenoh_config {self.config_file}" if self.config_file else ""]
        return ", ".join(p for p in parts if p) or "no endpoints"


def check_locators(locators: Sequence[str], flag: str) -> None:
    """Refuse a malformed locator with the flag that named it (command-line input)."""
    for locator in locators:
        if not _LOCATOR.match(locator):
            raise ComponentError(
                f"{flag} {locator!r}: not a Zenoh locator; give {LOCATOR_HELP}"
            )


def make_config(endpoints: Endpoints) -> zenoh.Config:
    """The session's configuration: the file's (if any), then the endpoints on top."""
    import zenoh

    if endpoints.config_file is not None:
        path = endpoints.config_file
        if not path.is_file():
            raise ComponentError(f"zenoh_config {path}: no such file")
        try:
            config = zenoh.Config.from_file(str(path))
        except Exception as exc:  # zenoh raises its own ZError with the parser's words
            raise ComponentError(f"zenoh_config {path}: not a valid Zenoh config: {exc}") from None
    else:
        config = zenoh.Config()
    settings: dict[str, Any] = {
        "mode": endpoints.mode,
        "scouting/multicast/enabled": endpoints.multicast_scouting,
        **endpoints.extra,
    }
    if endpoints.listen:
        settings["listen/endpoints"] = list(endpoints.listen)
    if endpoints.connect:
        settings["connect/endpoints"] = list(endpoints.connect)
    for key, value in settings.items():
        try:
            config.insert_json5(key, json.dumps(value))
        except Exception as exc:
            raise ComponentError(f"Zenoh configuration {key}={value!r}: {exc}") from None
    return config


def open_session(endpoints: Endpoints, where: str) -> zenoh.Session:
    """A peer session on ``endpoints``; a clear error (naming ``where``) when it fails,
    typically an endpoint that cannot be listened on (port taken, wrong address)."""
    import zenoh

    config = make_config(endpoints)
    try:
        return zenoh.open(config)
    except Exception as exc:
        raise ComponentError(
            f"{where}: cannot open a Zenoh session ({endpoints.describe()}): {exc}"
        ) from None


def endpoints_from_settings(settings: Any, resolve: Any) -> Endpoints:
    """The endpoints a sensor's or output's options name (``listen``, ``connect``,
    ``multicast_scouting``, ``zenoh_config`` relative to the workcell file)."""
    config = settings.zenoh_config
    return Endpoints(
        listen=tuple(settings.listen),
        connect=tuple(settings.connect),
        multicast_scouting=settings.multicast_scouting,
        config_file=resolve(config) if config is not None else None,
    )
