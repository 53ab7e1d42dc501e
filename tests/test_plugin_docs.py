"""docs/plugins.md documents every hook of reachflow/hookspecs.py, and only those.

The hook reference is written by hand from the hookspec docstrings; these tests make it
impossible to add, rename or re-parameterise a hook without updating the guide.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import pytest

from reachflow import PROJECT_NAME, hookspecs

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "plugins.md"
HEADING = re.compile(r"^#### `(reachflow_\w+)\((.*?)\)(?: -> [^`]+)?`\s*$", re.MULTILINE)


def hookspec_functions() -> dict[str, object]:
    marker = f"{PROJECT_NAME}_spec"
    return {
        name: func
        for name, func in inspect.getmembers(hookspecs, inspect.isfunction)
        if hasattr(func, marker)
    }


def documented_sections() -> dict[str, tuple[list[str], str]]:
    """Hook name -> (parameter names in its heading, text of its section)."""
    text = GUIDE.read_text(encoding="utf-8")
    reference = text[text.index("## Hook reference"):]
    matches = list(HEADING.finditer(reference))
    sections = {}
    for i, match in enumerate(matches):
        end = matches[i + 1].start() if i + 1 < len(matches) else len(reference)
        params = [p.split(":")[0].strip() for p in match.group(2).split(",") if p.strip()]
        sections[match.group(1)] = (params, reference[match.end():end])
    return sections


def squash(text: str) -> str:
    """Compare prose regardless of line wrapping and rst/markdown quoting."""
    return " ".join(text.replace("``", "`").replace(":class:", "").split())


def test_the_reference_documents_exactly_the_declared_hooks() -> None:
    declared = set(hookspec_functions())
    documented = set(documented_sections())
    assert declared, "no hookspecs found: the marker attribute changed?"
    assert declared - documented == set(), "hooks missing from docs/plugins.md"
    assert documented - declared == set(), "docs/plugins.md names hooks that do not exist"


@pytest.mark.parametrize("name", sorted(hookspec_functions()))
def test_each_hook_heading_lists_its_parameters_in_order(name: str) -> None:
    params = list(inspect.signature(hookspec_functions()[name]).parameters)
    assert documented_sections()[name][0] == params


@pytest.mark.parametrize("name", sorted(hookspec_functions()))
def test_each_hook_section_starts_with_its_docstring_summary(name: str) -> None:
    summary = inspect.getdoc(hookspec_functions()[name]).splitlines()[0]
    section = documented_sections()[name][1]
    assert squash(section).startswith(squash(summary))


@pytest.mark.parametrize("name", sorted(hookspec_functions()))
def test_each_parameter_is_described(name: str) -> None:
    section = documented_sections()[name][1]
    for param in inspect.signature(hookspec_functions()[name]).parameters:
        assert f"- **{param}**:" in section


@pytest.mark.parametrize("name", sorted(hookspec_functions()))
def test_firstresult_and_historic_hooks_say_so(name: str) -> None:
    opts = getattr(hookspec_functions()[name], f"{PROJECT_NAME}_spec")
    section = documented_sections()[name][1]
    if opts.get("firstresult"):
        assert "first non-None result" in section
    if opts.get("historic"):
        assert "historic" in section
