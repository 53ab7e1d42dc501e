"""The validation pipeline: ordered phases, each reporting every problem it finds.

1. YAML: syntax, refused tags, duplicate keys, alias bombs; the top level is a mapping.
2. Format version (``reachflow: 1``).
3. Component types (and the prediction method) resolve to installed plugins.
4. JSON Schema: the core schema, and each component block (and ``prediction.options``)
   against its type's options; then what each type's ``Settings`` check across options.
5. Cross-references: motions and the critical map name existing entries; joint counts;
   every service a component needs has one provider.
6. Checks across components (warnings only): overlapping areas, unmapped critical areas.
7. Checks plugins make across components (``reachflow_check_workcell``), on the built
   workcell: a robot's mode and the task it can serve.

A phase runs only if the phases before it found no error, because it relies on what they
established (options cannot be checked before the type is known; a reference cannot be
followed in a malformed mapping). Within a phase, everything is reported at once, so a
user fixes a file in as few rounds as possible.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from reachflow import __version__
from reachflow.components import Component
from reachflow.host import PluginHost
from reachflow.settings import SettingsError
from reachflow.workcell.auto_map import resolve_auto_critical_map
from reachflow.workcell.build import build_areas, build_workcell
from reachflow.workcell.component_types import ComponentBlock, resolve_component_types
from reachflow.workcell.errors import WARNING, Diagnostic, WorkcellInvalid, format_key_path
from reachflow.workcell.guard_check import check_guard
from reachflow.workcell.model import FORMAT_VERSION, Workcell
from reachflow.workcell.overrides import Override, apply_overrides, relocate
from reachflow.workcell.plugin_checks import plugin_checks
from reachflow.workcell.references import (
    DEFAULT_JOINT_COUNT,
    check_across,
    check_perception,
    check_references,
)
from reachflow.workcell.schema import (
    base_component_schema,
    component_schema,
    core_schema,
)
from reachflow.workcell.schema_errors import schema_diagnostics, show
from reachflow.workcell.services_check import check_services
from reachflow.workcell.yaml_loader import Locations, load_yaml_file


@dataclass
class ValidationResult:
    """What checking one file found: the workcell (None when an error was found) and
    every diagnostic, errors and warnings, in file order."""

    workcell: Workcell | None
    diagnostics: list[Diagnostic] = field(default_factory=list)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.is_error]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if not d.is_error]

    @property
    def ok(self) -> bool:
        return self.workcell is not None


def check_workcell(
    path: str | Path, host: PluginHost, overrides: Sequence[Override] = ()
) -> ValidationResult:
    """Run every phase on the file at ``path``, with ``overrides`` (``--set``) applied
    first; never raises for a mistake in the file. Diagnostics about an overridden value
    name its ``--set`` argument."""
    result = _check(path, host, overrides)
    if not overrides:
        return result
    return ValidationResult(result.workcell, relocate(result.diagnostics, overrides))


def _check(path: str | Path, host: PluginHost, overrides: Sequence[Override]) -> ValidationResult:
    file = str(path)
    try:
        loaded = load_yaml_file(path, file)
    except WorkcellInvalid as exc:
        return ValidationResult(None, exc.diagnostics)
    data, locations = loaded.data, loaded.locations
    if overrides and isinstance(data, dict):
        problems = apply_overrides(data, overrides)
        if problems:
            return ValidationResult(None, problems)

    problem = _top_level_problem(data, file)
    if problem is None:
        problem = _version_problem(data, locations, file)
    if problem is not None:
        return ValidationResult(None, [problem])

    blocks, errors = resolve_component_types(data, host, locations, file)
    if errors:
        return _failed(errors)
    errors = _schema_errors(data, blocks, locations, file)
    if errors:
        return _failed(errors)
    joint_count = next(
        (_joint_count(b.cls) for b in blocks if b.kind == "robot"), DEFAULT_JOINT_COUNT
    )
    errors = resolve_auto_critical_map(data, blocks, locations, file)
    errors += check_references(data, joint_count, locations, file)
    errors += check_services(blocks, host, locations, file)
    errors += check_guard(data, blocks, locations, file)
    perception = check_perception(data, blocks, locations, file)
    errors += [d for d in perception if d.severity != WARNING]
    if errors:
        return _failed(errors)
    warnings = check_across(data, build_areas(data), locations, file)
    warnings += [d for d in perception if d.severity == WARNING]
    workcell = build_workcell(data, Path(os.path.abspath(path)))
    checked = plugin_checks(workcell, host, locations, file)
    warnings += [d for d in checked if not d.is_error]
    errors = [d for d in checked if d.is_error]
    if errors:
        return _failed(errors + warnings)
    return ValidationResult(workcell, sorted(warnings, key=Diagnostic.sort_key))


def _failed(diagnostics: list[Diagnostic]) -> ValidationResult:
    return ValidationResult(None, sorted(diagnostics, key=Diagnostic.sort_key))


def _top_level_problem(data: Any, file: str) -> Diagnostic | None:
    if isinstance(data, dict):
        return None
    if data is None:
        message = (
            "the file is empty; a workcell is a YAML mapping that starts with "
            f"'reachflow: {FORMAT_VERSION}' and has at least 'sensor:' and 'areas:'"
        )
    else:
        held = "a list" if isinstance(data, list) else f"a single value ({data!r})"
        message = (
            f"the file holds {held}; a workcell is a mapping of keys "
            f"('reachflow: {FORMAT_VERSION}', 'sensor:', 'areas:' ...)"
        )
    return Diagnostic(file, 1, 1, "", message)


def _version_problem(data: dict[str, Any], locations: Locations, file: str) -> Diagnostic | None:
    if "reachflow" not in data:
        return Diagnostic(
            file, 1, 1, "",
            f"missing the format version; add 'reachflow: {FORMAT_VERSION}' as the first line",
        )
    version = data["reachflow"]
    pos = locations.value(("reachflow",))

    def problem(message: str) -> Diagnostic:
        return Diagnostic(file, pos.line, pos.col, "reachflow", message)

    if isinstance(version, bool) or not isinstance(version, int):
        return problem(
            f"{show(version)} is not a format version; expected an integer: "
            f"'reachflow: {FORMAT_VERSION}'"
        )
    if version > FORMAT_VERSION:
        return problem(
            f"format version {version} is newer than this reachflow ({__version__}) "
            f"understands (up to {FORMAT_VERSION}); upgrade reachflow "
            "(pip install -U reachflow) or write the file for version "
            f"{FORMAT_VERSION}"
        )
    if version < 1:
        return problem(f"format version {version} does not exist; write 'reachflow: 1'")
    return None


@functools.lru_cache(maxsize=1)
def _core_validator() -> Any:
    from jsonschema import Draft202012Validator

    return Draft202012Validator(core_schema())


@functools.lru_cache(maxsize=256)
def _component_validator(kind: str, cls: type[Component]) -> Any:
    from jsonschema import Draft202012Validator

    return Draft202012Validator(component_schema(kind, cls))


def _schema_errors(
    data: dict[str, Any], blocks: list[ComponentBlock], locations: Locations, file: str
) -> list[Diagnostic]:
    """Phase 4: the core schema on the whole file, then each component block against the
    schema composed for its type (reported with the block's path in front)."""
    found = schema_diagnostics(_core_validator().iter_errors(data), locations, file)
    for block in blocks:
        try:
            validator = _component_validator(block.kind, block.cls)
            errors = list(validator.iter_errors(block.block))
        except Exception as exc:  # a broken plugin schema ($ref to nowhere ...)
            pos = locations.value((*block.path, "type"))
            found.append(
                Diagnostic(
                    file, pos.line, pos.col, format_key_path((*block.path, "type")),
                    f"cannot check the options of {block.kind.replace('_', ' ')} type "
                    f"'{block.cls.type_name}': {type(exc).__name__}: {exc}; this is a bug in "
                    "its plugin: report it to the plugin's author",
                )
            )
            continue
        found.extend(schema_diagnostics(errors, locations, file, prefix=block.path))
        if not errors:
            found.extend(_settings_problems(block, locations, file))
    return list(dict.fromkeys(found))


def _settings_problems(block: ComponentBlock, locations: Locations, file: str) -> list[Diagnostic]:
    """What a type's ``Settings`` refuse beyond its schema (checks across its options),
    each at the block, or at the option it names a path to."""
    if block.cls.raw_options:
        return []
    common = set(base_component_schema(core_schema(), block.kind).get("properties", {}))
    options = {k: v for k, v in block.block.items() if k not in common and k != "type"}
    try:
        block.cls.Settings.from_options(options)
    except SettingsError as exc:
        found = []
        for path, at_key, message in exc.problems:
            full = (*block.path, *path)
            pos = locations.key(full) if at_key else locations.value(full)
            found.append(Diagnostic(file, pos.line, pos.col, format_key_path(full), message))
        return found
    return []


def _joint_count(cls: type[Component]) -> int:
    count = getattr(cls, "joint_count", DEFAULT_JOINT_COUNT)
    return count if isinstance(count, int) and count > 0 else DEFAULT_JOINT_COUNT
