"""The core schema file and the core's own option declarations say the same thing.

Three workcell sections belong to the core rather than to a plugin's component:
``tracking`` (:class:`TrackingConfig`), ``localizer`` (:class:`LocalizerOptions`) and
the option every task takes, ``task.resume_after_s`` (:class:`TaskCommon`). Their code
reads a :class:`reachflow.settings.Settings` declaration, like every component.

Why a test and not a schema generated from those declarations: ``schemas/
workcell.schema.json`` is a published file (DESIGN.md lists it; editors and outside tools
read it with no reachflow installed), so it stays a whole, readable file in the
repository, and reachflow validates against that same file. What would make it a second
declaration is the copies drifting apart, and this test forbids exactly that: every key,
type, bound, default and description of those sections must equal what the declaration
derives, and nothing may be on one side only.
"""

from __future__ import annotations

import pytest

from reachflow.perception.localize import LocalizerOptions
from reachflow.settings import Settings
from reachflow.workcell.model import ReactionConfig, TaskCommon, TrackingConfig
from reachflow.workcell.schema import core_schema


def section(*path: str) -> dict:
    node = core_schema()
    for key in path:
        node = node["properties"][key]
    return node


@pytest.mark.parametrize(
    ("path", "declaration"),
    [
        (("tracking",), TrackingConfig),
        (("localizer",), LocalizerOptions),
        (("reactions",), ReactionConfig),
    ],
    ids=["tracking", "localizer", "reactions"],
)
def test_a_core_section_is_its_declaration(path: tuple[str, ...], declaration: type[Settings]):
    derived = declaration.json_schema()
    written = section(*path)
    assert written["properties"] == derived["properties"]
    for keyword in ("additionalProperties", "required", *declaration.schema_extra):
        assert written.get(keyword) == derived.get(keyword), keyword


def test_the_tasks_common_options_are_their_declaration():
    written = {k: v for k, v in section("task")["properties"].items() if k != "type"}
    assert written == TaskCommon.json_schema()["properties"]


def test_the_dataclass_defaults_are_the_files():
    assert TrackingConfig() == TrackingConfig.from_options({})
    assert section("tracking")["properties"]["ttl_s"]["default"] == TrackingConfig().ttl_s
    assert LocalizerOptions().fov_deg == (57.0, 43.0)
    assert section("task")["properties"]["resume_after_s"]["default"] == 1.0
