"""The plugin host: finds plugins, loads them one by one, and keeps a registry of types.

Entry points in the ``reachflow`` group are imported one at a time. A plugin that fails
to import is recorded with its name, distribution, version and error, and the host goes
on; a workcell that needs one of its types then fails validation with that error
(pytest #1479 is what happens otherwise). ``REACHFLOW_DISABLE_PLUGIN_AUTOLOAD=1`` loads
no entry points but the built-ins; ``--no-plugin NAME`` (``blocked``) skips one.
"""

from __future__ import annotations

import contextlib
import os
import traceback
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import pluggy

from reachflow import PROJECT_NAME, hookspecs
from reachflow.components import KINDS, Component

ENTRY_POINT_GROUP = "reachflow"
AUTOLOAD_ENV = "REACHFLOW_DISABLE_PLUGIN_AUTOLOAD"
BUILTIN_PLUGIN = "builtin"


@dataclass
class PluginInfo:
    """One plugin as ``reachflow plugins`` reports it."""

    name: str
    distribution: str
    version: str
    hooks: list[str] = field(default_factory=list)
    component_types: list[str] = field(default_factory=list)
    error: str | None = None

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "distribution": self.distribution,
            "version": self.version,
            "hooks": self.hooks,
            "component_types": self.component_types,
            "error": self.error,
        }


@dataclass(frozen=True)
class TypeProvider:
    """Which plugin provides (or would have provided) a component type."""

    plugin: str
    distribution: str


class PluginHost:
    """Owns the pluggy manager and the component-type registry.

    The manager is private: the run, the CLI and tests call hooks through the methods
    below, so every call of a hook is one a reader can find by its name here.
    """

    def __init__(self) -> None:
        self._pm = pluggy.PluginManager(PROJECT_NAME)
        self._pm.add_hookspecs(hookspecs)
        self.plugins: dict[str, PluginInfo] = {}
        self._types: dict[tuple[str, str], type[Component]] = {}
        self._providers: dict[tuple[str, str], TypeProvider] = {}

    # ------------------------------------------------------------------ loading

    def load(self, *, autoload: bool | None = None, blocked: Iterable[str] = ()) -> None:
        """Load the built-ins and (unless disabled) every installed entry point."""
        blocked = set(blocked)
        if autoload is None:
            autoload = os.environ.get(AUTOLOAD_ENV, "").strip() in ("", "0")
        for ep in _entry_points():
            if ep.name in blocked or ep.name in self.plugins:
                continue
            if not autoload and ep.name != BUILTIN_PLUGIN:
                continue
            self._load_entry_point(ep)
        if BUILTIN_PLUGIN not in self.plugins:
            # Running from a source tree without the distribution's metadata installed.
            from reachflow import builtin

            self.register(builtin, name=BUILTIN_PLUGIN)
        self.check_pending()

    def _load_entry_point(self, ep: metadata.EntryPoint) -> None:
        dist = ep.dist.metadata["Name"] if ep.dist is not None else "?"
        version = ep.dist.version if ep.dist is not None else "?"
        info = PluginInfo(name=ep.name, distribution=dist, version=version)
        self.plugins[ep.name] = info
        try:
            module = ep.load()
        except Exception as exc:  # a broken plugin must not take the host down
            info.error = _describe(exc)
            return
        self.register(module, name=ep.name, info=info)

    def register(self, plugin: object, name: str, info: PluginInfo | None = None) -> None:
        """Register a plugin object (module or instance) and the component types it adds."""
        if info is None:
            info = PluginInfo(name=name, distribution="(in process)", version="")
            self.plugins[name] = info
        try:
            self._pm.register(plugin, name=name)
            for cls in self._types_of(plugin):
                self._add_type(cls, info)
        except Exception as exc:
            info.error = _describe(exc)
            if self._pm.is_registered(plugin):
                self._pm.unregister(plugin)
            return
        info.hooks = sorted(
            impl.name for impl in self._pm.get_hookcallers(plugin) or []
        )

    def _types_of(self, plugin: object) -> list[type[Component]]:
        """What ``plugin``'s own ``reachflow_component_types`` implementation returns:
        called through pluggy, so only a marked implementation counts."""
        types: list[type[Component]] = []
        for impl in self._pm.hook.reachflow_component_types.get_hookimpls():
            if impl.plugin is plugin:
                types.extend(impl.function() or [])
        return types

    def _add_type(self, cls: type[Component], info: PluginInfo) -> None:
        if cls.kind not in KINDS:
            raise TypeError(f"{cls.__name__}.kind is {cls.kind!r}; expected one of {KINDS}")
        if not cls.type_name:
            raise TypeError(f"{cls.__name__} has no type_name")
        key = (cls.kind, cls.type_name)
        if key in self._types and self._types[key] is not cls:
            other = self._providers[key].plugin
            raise TypeError(
                f"{cls.kind} type {cls.type_name!r} is already provided by plugin {other!r}"
            )
        self._types[key] = cls
        self._providers[key] = TypeProvider(info.name, info.distribution)
        info.component_types.append(f"{cls.kind}:{cls.type_name}")

    # ------------------------------------------------------------------ calling hooks

    @contextlib.contextmanager
    def attached(self, plugin: object, name: str) -> Iterator[None]:
        """Register ``plugin`` (an output, the CLI's console reporter) for one run."""
        self._pm.register(plugin, name=name)
        try:
            yield
        finally:
            if self._pm.is_registered(plugin):
                self._pm.unregister(plugin)

    def check_pending(self) -> None:
        """Fail on a hook implementation no specification matches (a misspelt name)."""
        self._pm.check_pending()

    def is_attached(self, name: str) -> bool:
        return self._pm.has_plugin(name)

    def publish(self, event: dict[str, Any]) -> None:
        """``reachflow_event``: one event of the run to every subscriber plugin (none
        called, and no call made, when no plugin implements it: a replay without
        outputs)."""
        hook = self._pm.hook.reachflow_event
        if hook.get_hookimpls():
            hook(event=event)

    def run_started(self, workcell: Any, options: dict[str, Any]) -> None:
        self._pm.hook.reachflow_run_start(workcell=workcell, options=options)

    def run_ended(self, summary: dict[str, Any]) -> None:
        self._pm.hook.reachflow_run_end(summary=summary)

    def add_commands(self, subparsers: Any) -> None:
        self._pm.hook.reachflow_add_commands(subparsers=subparsers)

    def workcell_checks(self) -> list[tuple[str, Callable[[Any], Any]]]:
        """(plugin name, check) for each ``reachflow_check_workcell`` implementation, to
        be called one by one so that a check that raises cannot hide the others."""
        checks = []
        for impl in self._pm.hook.reachflow_check_workcell.get_hookimpls():
            function, names = impl.function, impl.argnames

            def check(workcell: Any, function: Any = function, names: Any = names) -> Any:
                return function(**{name: {"workcell": workcell}[name] for name in names})

            checks.append((impl.plugin_name, check))
        return checks

    # ------------------------------------------------------------------ registry

    def component_type(self, kind: str, type_name: str) -> type[Component] | None:
        return self._types.get((kind, type_name))

    def all_types(self) -> list[tuple[str, str]]:
        """(kind, type name) of every registered type, sorted."""
        return sorted(self._types)

    def type_names(self, kind: str) -> list[str]:
        return sorted(name for k, name in self._types if k == kind)

    def provider(self, kind: str, type_name: str) -> TypeProvider | None:
        return self._providers.get((kind, type_name))

    def load_errors(self) -> dict[str, PluginInfo]:
        return {name: info for name, info in self.plugins.items() if info.error}

    def failed_provider(self, type_name: str) -> PluginInfo | None:
        """A plugin that failed to load and probably provides ``type_name``.

        A failed plugin cannot tell us its types, so we match by name: the entry-point
        name or distribution name contains the type name (``reachflow-pybullet`` and
        ``pybullet``), or the type name starts with the entry-point name.
        """
        for info in self.load_errors().values():
            names = {info.name.lower(), info.distribution.lower().removeprefix("reachflow-")}
            t = type_name.lower()
            if any(n and (n in t or t in n) for n in names):
                return info
        return None


def plugin_names() -> list[str]:
    """Entry-point names of every installed plugin (what ``--no-plugin`` accepts)."""
    return sorted({ep.name for ep in _entry_points()})


def _entry_points() -> list[metadata.EntryPoint]:
    eps = list(metadata.entry_points(group=ENTRY_POINT_GROUP))
    # Built-ins first so they can never be shadowed by a plugin loaded before them.
    eps.sort(key=lambda ep: (ep.name != BUILTIN_PLUGIN, ep.name))
    return eps


def _describe(exc: BaseException) -> str:
    last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
    where = f" ({last[0].filename}:{last[0].lineno})" if last else ""
    return f"{type(exc).__name__}: {exc}{where}"


def load_host(*, autoload: bool | None = None, blocked: Iterable[str] = ()) -> PluginHost:
    """A host with the built-ins and every installed plugin loaded."""
    host = PluginHost()
    host.load(autoload=autoload, blocked=blocked)
    return host
