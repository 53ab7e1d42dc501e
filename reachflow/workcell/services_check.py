"""Phase 5 (part): every service a component needs has exactly one provider.

Components declare the services they provide, need and want (:mod:`reachflow.services`).
A need nobody provides, or a service two components provide, is reported at the
component's ``type`` with the installed types that would provide it, so a user learns
what to add before anything is opened.
"""

from __future__ import annotations

from reachflow.host import PluginHost
from reachflow.services import CORE_PROVIDES, service_name
from reachflow.workcell.component_types import ComponentBlock
from reachflow.workcell.errors import Diagnostic, format_key_path
from reachflow.workcell.schema import COMPONENT_KEYS, COMPONENT_LIST_KEYS
from reachflow.workcell.yaml_loader import Locations


def check_services(
    blocks: list[ComponentBlock], host: PluginHost, locations: Locations, file: str
) -> list[Diagnostic]:
    providers: dict[type, list[ComponentBlock]] = {}
    for block in blocks:
        for service in block.cls.provides:
            providers.setdefault(service, []).append(block)
    problems: list[Diagnostic] = []

    def report(block: ComponentBlock, message: str) -> None:
        path = (*block.path, "type")
        pos = locations.value(path)
        problems.append(Diagnostic(file, pos.line, pos.col, format_key_path(path), message))

    for service, offering in providers.items():
        if service in CORE_PROVIDES or len(offering) > 1:
            names = [f"{format_key_path(b.path)} ({b.cls.type_name})" for b in offering]
            others = "the run itself" if service in CORE_PROVIDES else ", ".join(names[:-1])
            report(
                offering[-1],
                f"{service_name(service)} is provided by {others} already; a run has one "
                f"provider of each service: remove one of them",
            )
    for block in blocks:
        for service in block.cls.needs:
            if service in CORE_PROVIDES or service in providers:
                continue
            report(block, _missing_message(block, service, host))
    return problems


def _missing_message(block: ComponentBlock, service: type, host: PluginHost) -> str:
    """``pybullet-operator needs RobotScene, which no component of this workcell
    provides; installed types that provide it: robot pybullet (write robot: {type: ...})``"""
    name = service_name(service)
    offering = [
        (kind, type_name)
        for kind, type_name in host.all_types()
        if service in host.component_type(kind, type_name).provides  # type: ignore[union-attr]
    ]
    message = f"{block.cls.type_name} needs {name}, which no component of this workcell provides"
    if not offering:
        return f"{message}; no installed plugin provides it: install one that does"
    kind, type_name = offering[0]
    listing = ", ".join(f"{k.replace('_', ' ')} {t}" for k, t in offering)
    add = f"{_key_for(kind)}: {{type: {type_name}, ...}}"
    return f"{message}; installed types that provide it: {listing} (add {add})"


def _key_for(kind: str) -> str:
    for key, key_kind in COMPONENT_KEYS.items():
        if key_kind == kind:
            return key
    for key, key_kind in COMPONENT_LIST_KEYS.items():
        if key_kind == kind:
            return f"{key}: [...]"
    return kind
