"""Phase 3: every component block's ``type`` names a type an installed plugin provides.

The same holds for ``prediction.method``: a prediction method is a ``predictor`` type.

This runs before the schema check because a block's options can only be checked once
its type (and so its options schema) is known. An unknown type is reported with the
installed types of that kind, a "did you mean", and, when a plugin that would provide it
failed to import, that plugin's error: the user learns *why* the type is missing.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from reachflow.components import KINDS, Component
from reachflow.host import PluginHost
from reachflow.workcell.errors import Diagnostic, KeyPath, did_you_mean, format_key_path
from reachflow.workcell.model import PredictionConfig
from reachflow.workcell.schema import (
    COMPONENT_KEYS,
    COMPONENT_LIST_KEYS,
    PREDICTOR,
    options_schema_problem,
)
from reachflow.workcell.yaml_loader import Locations


@dataclass(frozen=True)
class ComponentBlock:
    """A component block of the file whose ``type`` resolved to an installed class."""

    path: KeyPath
    kind: str
    cls: type[Component]
    block: dict[str, Any]
    """The block as written: ``type`` and the options (a predictor's: its options)."""


def iter_component_blocks(data: dict[str, Any]) -> Iterator[tuple[KeyPath, str, Any]]:
    """(path, kind, block) for every place a component may be written, in file order of
    the keys; ``block`` is whatever the file holds there (maybe not a mapping)."""
    for key, value in data.items():
        if key in COMPONENT_KEYS:
            yield (key,), COMPONENT_KEYS[key], value
        elif key in COMPONENT_LIST_KEYS and isinstance(value, list):
            for index, item in enumerate(value):
                yield (key, index), COMPONENT_LIST_KEYS[key], item


def predictor_block(data: dict[str, Any]) -> tuple[str, dict[str, Any]] | None:
    """The prediction method the file names (``fused`` when it names none) and its
    ``prediction.options``; None where the schema check has to say what is wrong."""
    prediction = data.get("prediction", {})
    if not isinstance(prediction, dict):
        return None
    method = prediction.get("method", PredictionConfig.method)
    options = prediction.get("options", {})
    if not isinstance(method, str) or not isinstance(options, dict):
        return None
    return method, options


def resolve_component_types(
    data: dict[str, Any], host: PluginHost, locations: Locations, file: str
) -> tuple[list[ComponentBlock], list[Diagnostic]]:
    """The resolved blocks, and an error for every ``type`` no installed plugin provides
    (or whose plugin's options schema is broken). Blocks without a string ``type`` are
    left to the schema check, which says what is missing."""
    blocks: list[ComponentBlock] = []
    problems: list[Diagnostic] = []
    for path, kind, block in iter_component_blocks(data):
        if not isinstance(block, dict) or not isinstance(block.get("type"), str):
            continue
        type_name = block["type"]
        type_path = (*path, "type")
        pos = locations.value(type_path)

        def report(message: str, pos: Any = pos, type_path: KeyPath = type_path) -> None:
            problems.append(
                Diagnostic(file, pos.line, pos.col, format_key_path(type_path), message)
            )

        cls = host.component_type(kind, type_name)
        if cls is None:
            report(unknown_type_message(kind, type_name, host))
            continue
        problem = options_schema_problem(kind, cls)
        if problem is not None:
            report(_broken_schema_message(kind, type_name, host, problem))
            continue
        blocks.append(ComponentBlock(path, kind, cls, block))
    found = predictor_block(data)
    if found is not None:
        method, options = found
        cls = host.component_type(PREDICTOR, method)
        pos = locations.value(("prediction", "method"))
        where = "prediction.method"
        if cls is None:
            message = unknown_type_message(PREDICTOR, method, host)
            problems.append(Diagnostic(file, pos.line, pos.col, where, message))
        elif (problem := options_schema_problem(PREDICTOR, cls)) is not None:
            message = _broken_schema_message(PREDICTOR, method, host, problem)
            problems.append(Diagnostic(file, pos.line, pos.col, where, message))
        else:
            blocks.append(ComponentBlock(("prediction", "options"), PREDICTOR, cls, options))
    return blocks, problems


def unknown_type_message(kind: str, type_name: str, host: PluginHost) -> str:
    """``unknown sensor type 'kinnect'; did you mean 'kinect'? installed: replay, ...``"""
    noun = _noun(kind)
    installed = host.type_names(kind)
    listing = ", ".join(installed) if installed else "none"
    failed = host.failed_provider(type_name)
    if failed is not None:
        return (
            f"{noun} type '{type_name}' is not available: plugin '{failed.name}' "
            f"({failed.distribution}) failed to load: {failed.error}; fix or reinstall "
            f"that plugin; installed {noun} types: {listing}"
        )
    hint = did_you_mean(type_name, installed)
    message = f"unknown {noun} type '{type_name}'{hint}{' ' if hint else '; '}installed: {listing}"
    elsewhere = [k for k in KINDS if k != kind and host.component_type(k, type_name)]
    if elsewhere:
        where = {"output": "outputs", PREDICTOR: "prediction.method"}.get(
            elsewhere[0], elsewhere[0]
        )
        other = _article(_noun(elsewhere[0]))
        message += f"; '{type_name}' is {other} type: write it under {where}"
    elif type_name in FIRST_PARTY_TYPES:
        message += f" (its plugin: pip install {FIRST_PARTY_TYPES[type_name]})"
    elif not hint:
        message += " (if a plugin provides it, install that plugin)"
    return message


FIRST_PARTY_TYPES = {
    "can-signals": "reachflow-can",
    "kinect": "reachflow-freenect",
    "mediapipe-pose": "reachflow-mediapipe",
    "openpose": "reachflow-openpose",
    "timeline-plot": "reachflow-plot",
    "pybullet": "reachflow-pybullet",
    "pybullet-operator": "reachflow-pybullet",
    "pybullet-camera": "reachflow-pybullet",
    "rerun": "reachflow-rerun",
    "replay": "reachflow-replay",
    "ur-rtde": "reachflow-ur",
    "zenoh": "reachflow-zenoh",
}
"""The distribution under plugins/ that provides each first-party type, so that the hint
for a type that is not installed names the package that really has it (the plot plugin
is ``reachflow-plot``, not ``reachflow-timeline-plot``). tests/test_edges_cli.py keeps
it equal to what the installed plugins register."""


def _broken_schema_message(kind: str, type_name: str, host: PluginHost, problem: str) -> str:
    provider = host.provider(kind, type_name)
    who = f"plugin '{provider.plugin}' ({provider.distribution})" if provider else "its plugin"
    return (
        f"{_noun(kind)} type '{type_name}' cannot be checked: {problem}; this is a bug in "
        f"{who}: report it to the plugin's author"
    )


def _noun(kind: str) -> str:
    return kind.replace("_", " ")


def _article(noun: str) -> str:
    return f"an {noun}" if noun[:1] in "aeiou" else f"a {noun}"
