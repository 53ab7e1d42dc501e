"""reachflow: predict where an operator's hand is reaching and pause a cobot heading there.

reachflow is a comfort and productivity aid on top of a collaborative robot's own
safety functions. It is not a safety function.

Plugins import the hook marker from here, never from pluggy::

    from reachflow import hookimpl
"""

from __future__ import annotations

import pluggy

__version__ = "0.1.0"

PROJECT_NAME = "reachflow"

hookimpl = pluggy.HookimplMarker(PROJECT_NAME)
"""Marker for plugin hook implementations."""

hookspec = pluggy.HookspecMarker(PROJECT_NAME)
"""Marker for hook specifications; only :mod:`reachflow.hookspecs` uses it."""

__all__ = ["PROJECT_NAME", "__version__", "hookimpl", "hookspec"]
