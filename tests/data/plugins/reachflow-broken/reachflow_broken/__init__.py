"""A plugin that cannot be imported (it would provide the output type ``broken-widget``)."""

from __future__ import annotations

raise RuntimeError("reachflow-broken is broken on purpose (test data)")
