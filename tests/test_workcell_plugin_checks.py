"""The final validation phase: plugins check a workcell across components.

``reachflow_check_workcell`` runs only once every other phase passed; its problems come
back located like every other diagnostic, a warning does not stop the workcell loading,
and a plugin whose check raises is named without hiding the other plugins' problems.
"""

from __future__ import annotations

from pathlib import Path

from test_workcell_fakes import MINIMAL, make_host, write

from reachflow import hookimpl
from reachflow.workcell import WorkcellProblem, check_workcell
from reachflow.workcell.errors import WARNING
from reachflow.workcell.model import Workcell


class NeedsTwoAreas:
    @hookimpl
    def reachflow_check_workcell(self, workcell: Workcell) -> list[WorkcellProblem]:
        if len(workcell.areas) < 2:
            return [WorkcellProblem(("areas", "N"), "a second area is needed", at_key=True)]
        return []


class Advises:
    @hookimpl
    def reachflow_check_workcell(self, workcell: Workcell) -> list[WorkcellProblem]:
        return [WorkcellProblem(("sensor", "positions"), "consider a longer session",
                                severity=WARNING)]


class Broken:
    @hookimpl
    def reachflow_check_workcell(self) -> list[WorkcellProblem]:
        raise RuntimeError("oops")


def test_problems_are_located_and_warnings_do_not_stop_loading(tmp_path: Path) -> None:
    host = make_host()
    host.register(Advises(), name="advises")
    result = check_workcell(write(tmp_path, MINIMAL), host)
    assert result.ok
    [warning] = [d.format() for d in result.warnings]
    assert warning.endswith("wc.yaml:2:35: sensor.positions: warning: consider a longer session")

    host.register(NeedsTwoAreas(), name="two-areas")
    result = check_workcell(write(tmp_path, MINIMAL), host)
    assert not result.ok
    [error] = [d.format() for d in result.errors]
    assert error.endswith("wc.yaml:4:3: areas.N: a second area is needed")
    assert len(result.warnings) == 1


def test_a_check_that_raises_names_its_plugin_and_the_others_still_run(tmp_path: Path) -> None:
    host = make_host()
    host.register(Broken(), name="broken-check")
    host.register(NeedsTwoAreas(), name="two-areas")
    messages = [d.message for d in check_workcell(write(tmp_path, MINIMAL), host).errors]
    assert any(m.startswith("plugin 'broken-check' failed to check the workcell: "
                            "RuntimeError: oops") for m in messages), messages
    assert "a second area is needed" in messages


def test_the_phase_waits_for_the_others(tmp_path: Path) -> None:
    host = make_host()
    host.register(NeedsTwoAreas(), name="two-areas")
    text = MINIMAL.replace("radius: 0.08", "radius: -0.08")
    messages = [d.message for d in check_workcell(write(tmp_path, text), host).errors]
    assert messages and "a second area is needed" not in messages
