"""Plugins keep to the public API: ``reachflow.api`` and the ``hookimpl`` marker.

Every module of every first-party plugin package under ``plugins/*/reachflow_*/`` is
parsed, and each import of reachflow must be ``from reachflow import hookimpl`` or come
from ``reachflow.api``. A plugin written against internals breaks silently when they
move; this test is how the project finds out first. (A plugin's own tests may reach
further, for fakes and fixtures: they ship with the plugin, not in its package.)
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import reachflow.api as api

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p for p in (ROOT / "plugins").glob("*/reachflow_*") if p.is_dir())
ALLOWED_ROOT_NAMES = {"hookimpl"}


def reachflow_imports(path: Path) -> list[tuple[int, str]]:
    """(line, what) for every import of a reachflow module that is not the public API."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    private: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                inside = alias.name == "reachflow" or alias.name.startswith("reachflow.")
                if inside and alias.name != "reachflow.api":
                    private.append((node.lineno, f"import {alias.name}"))
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            module = node.module
            if module == "reachflow":
                names = {a.name for a in node.names}
                if not names <= ALLOWED_ROOT_NAMES | {"api"}:
                    private.append((node.lineno, f"from reachflow import {sorted(names)}"))
            elif module.startswith("reachflow.") and module != "reachflow.api":
                private.append((node.lineno, f"from {module} import ..."))
    return private


def test_there_are_plugin_packages_to_check():
    assert len(PACKAGES) >= 8


@pytest.mark.parametrize("package", PACKAGES, ids=[p.name for p in PACKAGES])
def test_a_first_party_plugin_imports_only_the_public_api(package: Path):
    found = [
        f"{path.relative_to(ROOT)}:{line}: {what}"
        for path in sorted(package.rglob("*.py"))
        for line, what in reachflow_imports(path)
    ]
    assert not found, "import these from reachflow.api instead:\n" + "\n".join(found)


def test_the_checker_sees_a_private_import(tmp_path: Path):
    module = tmp_path / "m.py"
    module.write_text(
        "from reachflow import hookimpl\n"
        "from reachflow.api import Source\n"
        "def f():\n    from reachflow.tracker import Tracker\n"
        "import reachflow.clock\n"
    )
    assert sorted(reachflow_imports(module)) == [
        (4, "from reachflow.tracker import ..."), (5, "import reachflow.clock"),
    ]


def test_every_name_the_api_lists_is_importable_from_it():
    missing = [name for name in api.__all__ if not hasattr(api, name)]
    assert not missing
