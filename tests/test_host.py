"""The plugin host: registration, type registry, isolation of broken plugins."""

from __future__ import annotations

import types

import pluggy
import pytest

from reachflow import hookimpl
from reachflow.components import Component, Output, Source
from reachflow.host import PluginHost, PluginInfo, load_host


class FakeSensor(Source):
    type_name = "fake"


class FakeOutput(Output):
    type_name = "fake-out"


def plugin_with(*classes):
    class Plugin:
        @hookimpl
        def reachflow_component_types(self):
            return list(classes)

    return Plugin()


def test_registered_types_are_found_by_kind_and_name():
    host = PluginHost()
    host.register(plugin_with(FakeSensor, FakeOutput), name="fakes")
    assert host.component_type("sensor", "fake") is FakeSensor
    assert host.component_type("output", "fake-out") is FakeOutput
    assert host.component_type("output", "fake") is None  # kinds are separate namespaces
    assert host.type_names("sensor") == ["fake"]
    assert host.provider("sensor", "fake").plugin == "fakes"
    assert host.plugins["fakes"].component_types == ["sensor:fake", "output:fake-out"]
    assert host.plugins["fakes"].hooks == ["reachflow_component_types"]


def test_a_type_claimed_twice_is_an_error_of_the_second_plugin_only():
    class Again(Source):
        type_name = "fake"

    host = PluginHost()
    host.register(plugin_with(FakeSensor), name="first")
    host.register(plugin_with(Again), name="second")
    assert host.component_type("sensor", "fake") is FakeSensor
    assert "already provided by plugin 'first'" in host.plugins["second"].error
    assert not host.is_attached("second")


def test_a_type_with_an_unknown_kind_is_rejected_with_its_name():
    class Odd(Component):
        type_name = "odd"
        kind = "gripper"

    host = PluginHost()
    host.register(plugin_with(Odd), name="odd")
    assert "Odd.kind is 'gripper'" in host.plugins["odd"].error


def test_a_plugin_raising_in_its_registration_hook_does_not_stop_the_host():
    class Broken:
        @hookimpl
        def reachflow_component_types(self):
            raise RuntimeError("no licence file")

    host = PluginHost()
    host.register(Broken(), name="broken")
    host.register(plugin_with(FakeSensor), name="good")
    assert "RuntimeError: no licence file" in host.plugins["broken"].error
    assert host.component_type("sensor", "fake") is FakeSensor


def test_failed_provider_is_matched_by_plugin_or_distribution_name():
    host = PluginHost()
    host.plugins["pybullet"] = PluginInfo(
        "pybullet", "reachflow-pybullet", "0.1", error="ImportError: no module named pybullet"
    )
    assert host.failed_provider("pybullet").distribution == "reachflow-pybullet"
    assert host.failed_provider("kinect") is None


def test_a_misspelled_hook_is_refused_by_check_pending():
    module = types.ModuleType("typo_plugin")

    @hookimpl
    def reachflow_evnet(event):  # typo of reachflow_event
        pass

    module.reachflow_evnet = reachflow_evnet
    host = PluginHost()
    host.register(module, name="typo")
    with pytest.raises(pluggy.PluginValidationError, match="reachflow_evnet"):
        host.check_pending()


def test_autoload_can_be_disabled_but_builtins_always_load(monkeypatch):
    monkeypatch.setenv("REACHFLOW_DISABLE_PLUGIN_AUTOLOAD", "1")
    host = load_host()
    assert list(host.plugins) == ["builtin"]
    assert host.component_type("output", "event-log") is not None


def test_a_blocked_plugin_is_not_loaded():
    host = load_host(blocked=["replay"])
    assert "replay" not in host.plugins
    assert host.component_type("sensor", "replay") is None
