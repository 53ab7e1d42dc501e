"""Every declared option is read, and no first-party component reads its options raw.

An option that is accepted, documented and parsed but never read is worse than none: the
user sets it and nothing happens (the UR robot's ``pause_on_link_loss`` was one). And an
option read raw (``self.options.get(key, default)``) is an option declared a second
time, with a default that can drift from the declaration's.

How "read" is found: every first-party component type (all kinds, the prediction methods
included) comes from a distribution, whose package is the folder of the type's top-level
module (``reachflow``, ``reachflow_ur`` …); a type's options may also be read by the
packages of its base classes and of its Settings' bases (the ``pybullet`` robot moves
like the built-in ``kinematic`` one). Those packages' source is parsed, and an option
counts as read when some attribute of its name is loaded (``settings.speed``,
``self.settings.speed``), outside the option declarations and the ``problems()`` checks
(a check does not make the component use an option) and not as a method being called
(``brake.pause_on_link_loss()`` is a method of the same name, not the option).
Nested settings (``dropout.fraction``) are checked the same way. It is a name-level
test, so it can be fooled by an unrelated attribute of the same name; it cannot miss an
option that is read.
"""

from __future__ import annotations

import ast
import functools
import importlib
import inspect
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import pytest

from reachflow.components import Component
from reachflow.host import load_host
from reachflow.settings import Settings, nested_settings

HOST = load_host()
TYPES = sorted(
    ((kind, name, cls) for (kind, name), cls in HOST._types.items()),
    key=lambda t: (t[0], t[1]),
)


def first_party(cls: type) -> bool:
    return cls.__module__.split(".")[0].startswith("reachflow")


def package_folder(cls: type) -> Path:
    top = importlib.import_module(cls.__module__.split(".")[0])
    assert top.__file__ is not None
    return Path(top.__file__).parent


@functools.cache
def sources(folder: Path) -> tuple[tuple[Path, ast.Module], ...]:
    return tuple((path, ast.parse(path.read_text(encoding="utf-8"), str(path)))
                 for path in sorted(folder.rglob("*.py")))


def is_settings_class(node: ast.ClassDef) -> bool:
    """A class body that declares options: ``name: type = option(...)``."""
    return any(
        isinstance(item, ast.AnnAssign)
        and isinstance(item.value, ast.Call)
        and getattr(item.value.func, "id", None) == "option"
        for item in node.body
    )


def loads_outside_settings(tree: ast.AST) -> Iterator[str]:
    """Names of attributes loaded and not called, outside the declarations of options and
    the ``problems()`` checks of Settings classes (their other methods, which derive what
    the component uses, count)."""
    called = {id(node.func) for node in ast.walk(tree) if isinstance(node, ast.Call)}
    skipped: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef) and is_settings_class(node):
            for item in node.body:
                declaration = isinstance(item, ast.AnnAssign)
                check = isinstance(item, ast.FunctionDef) and item.name == "problems"
                if declaration or check:
                    skipped.add(id(item))
    stack: list[ast.AST] = [tree]
    while stack:
        node = stack.pop()
        if id(node) in skipped:
            continue
        loaded = isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Load)
        if loaded and id(node) not in called:
            yield node.attr
        stack.extend(ast.iter_child_nodes(node))


@functools.cache
def read_names(folder: Path) -> frozenset[str]:
    return frozenset(name for _, tree in sources(folder) for name in loads_outside_settings(tree))


def declared(settings: type[Settings], prefix: str = "") -> Iterator[tuple[str, str]]:
    """(dotted option, attribute name) of every option, nested settings included."""
    for f in settings.fields():
        yield prefix + f.key, f.name
        for nested in nested_settings(f.hint):
            yield from declared(nested, f"{prefix}{f.key}.")


@pytest.mark.parametrize(("kind", "name", "cls"), TYPES, ids=[f"{k}:{n}" for k, n, _ in TYPES])
def test_every_declared_option_is_read(kind: str, name: str, cls: type[Component]) -> None:
    assert not cls.raw_options, f"{kind} {name}: first-party types declare Settings"
    owners = {c for c in (*cls.__mro__, *cls.Settings.__mro__) if first_party(c)}
    read = frozenset().union(*(read_names(package_folder(c)) for c in owners))
    unread = [option for option, attribute in declared(cls.Settings) if attribute not in read]
    assert unread == [], f"{kind} {name}: declared but never read: {', '.join(unread)}"


def component_modules() -> list[object]:
    """Modules defining a first-party component type or one of its first-party bases."""
    modules = {}
    for _, _, cls in TYPES:
        for base in cls.__mro__:
            module = sys.modules.get(base.__module__)
            if module is not None and issubclass(base, Component):
                modules[module.__name__] = module
    return [modules[name] for name in sorted(modules)]


def raw_reads(tree: ast.Module, component_classes: set[str]) -> Iterator[tuple[int, str]]:
    """``self.options`` read in a component class (the base class sets it only for the
    escape hatch); ``options.get(`` or ``options[`` on an ``options`` parameter (hook
    implementations aside: their ``options`` are the run's)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef) and node.name in component_classes:
            for inner in ast.walk(node):
                if (
                    isinstance(inner, ast.Attribute)
                    and isinstance(inner.ctx, ast.Load)
                    and inner.attr == "options"
                    and isinstance(inner.value, ast.Name)
                    and inner.value.id == "self"
                ):
                    yield inner.lineno, "self.options"
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            hook = any("hookimpl" in ast.unparse(d) for d in node.decorator_list)
            params = {a.arg for a in [*node.args.args, *node.args.kwonlyargs]}
            if hook or "options" not in params:
                continue
            for inner in ast.walk(node):
                target = None
                if isinstance(inner, ast.Subscript):
                    target, what = inner.value, "options["
                elif (
                    isinstance(inner, ast.Call)
                    and isinstance(inner.func, ast.Attribute)
                    and inner.func.attr == "get"
                ):
                    target, what = inner.func.value, "options.get("
                if isinstance(target, ast.Name) and target.id == "options":
                    yield inner.lineno, what


@pytest.mark.parametrize("module", component_modules(), ids=lambda m: m.__name__)
def test_no_component_reads_its_options_raw(module: object) -> None:
    path = Path(inspect.getfile(module))  # type: ignore[arg-type]
    classes = {
        name for name, value in vars(module).items()
        if isinstance(value, type) and issubclass(value, Component)
        and value.__module__ == module.__name__  # type: ignore[attr-defined]
    }
    found = list(raw_reads(ast.parse(path.read_text(encoding="utf-8")), classes))
    assert found == [], "; ".join(f"{path}:{line}: reads {what}" for line, what in found)


def test_the_scans_find_what_they_look_for() -> None:
    tree = ast.parse(textwrap.dedent("""
        class Robot:
            def __init__(self, options, context):
                self.speed = options.get("speed", 1.0)
                self.start = self.options["start"]

            @hookimpl
            def reachflow_run_start(self, options):
                options.get("predict")

        class RobotSettings(Settings):
            speed: float = option(1.0, description="Speed.")

            def problems(self):
                return self.gui

        brake.pause_on_link_loss()
        step = settings.step_s
    """))
    assert sorted(what for _, what in raw_reads(tree, {"Robot"})) == [
        "options.get(", "self.options"
    ]
    loads = set(loads_outside_settings(tree))
    assert "step_s" in loads
    assert "pause_on_link_loss" not in loads and "gui" not in loads
