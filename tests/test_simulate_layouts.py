"""The evaluation layouts in workcells/eval/: what they model, and that they are usable."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from reachflow.geometry import Area
from reachflow.simulate import simulate_session
from reachflow.simulate.options import SimulatedOperatorSettings

EVAL = Path(__file__).resolve().parent.parent / "workcells" / "eval"
LAYOUTS = sorted(EVAL.glob("*.yaml"))
SCHEMA_LINE = "# yaml-language-server: $schema=../../schemas/workcell.schema.json"

# The thesis' quality-control separations, N→Right / N→Left / Right↔Left, in metres.
THESIS_SEPARATIONS = {
    "qc-large.yaml": (0.68, 0.68, 0.89),
    "qc-medium.yaml": (0.49, 0.68, 0.61),
    "qc-short.yaml": (0.49, 0.54, 0.38),
}


def load(path: Path) -> tuple[dict, dict[str, Area]]:
    data = yaml.safe_load(path.read_text())
    areas = {
        name: Area(name, tuple(a["center"]), a["radius"], a["height"], a.get("critical", False))
        for name, a in data["areas"].items()
    }
    return data, areas


def planar(a: Area, b: Area) -> float:
    return math.dist(a.center, b.center)


def test_there_are_layouts_for_every_case():
    names = {p.name for p in LAYOUTS}
    assert set(THESIS_SEPARATIONS) <= names
    assert {"three-critical.yaml", "dense-15cm.yaml", "table-7.yaml", "table-8.yaml"} <= names


@pytest.mark.parametrize("path", LAYOUTS, ids=lambda p: p.name)
def test_layout_header_and_keys(path):
    lines = path.read_text().splitlines()
    assert lines[0] == SCHEMA_LINE
    comments = list(itertools.takewhile(lambda line: line.startswith("#"), lines))
    assert len(comments) >= 4  # says what it models
    data, areas = load(path)
    assert data["reachflow"] == 1 and data["name"]
    sensor = data["sensor"]
    assert sensor["type"] == "simulated-operator"
    assert isinstance(sensor["seed"], int) and 60 <= sensor["reaches"] <= 120
    assert data["prediction"]["method"] == "fused"
    assert "tracking" in data
    assert not {"robot", "task", "joint_states", "motions", "critical_map"} & set(data)
    for area in areas.values():
        # 6-8 cm at a standing bench; down to 4.5 cm on the seated table layouts
        assert 0.045 <= area.radius <= 0.08 and area.height == pytest.approx(0.10)
        assert area.center[2] == pytest.approx(0.80)
    for a, b in itertools.combinations(areas.values(), 2):
        assert not a.overlaps(b), (a.name, b.name)


@pytest.mark.parametrize("name", sorted(THESIS_SEPARATIONS))
def test_quality_control_layouts_match_the_thesis_separations(name):
    _, areas = load(EVAL / name)
    assert [n for n, a in areas.items() if a.critical] == ["Right", "Left"]
    assert not areas["N"].critical
    to_right, to_left, between = THESIS_SEPARATIONS[name]
    assert planar(areas["N"], areas["Right"]) == pytest.approx(to_right, abs=0.005)
    assert planar(areas["N"], areas["Left"]) == pytest.approx(to_left, abs=0.005)
    assert planar(areas["Right"], areas["Left"]) == pytest.approx(between, abs=0.005)


def test_three_critical_layout():
    _, areas = load(EVAL / "three-critical.yaml")
    assert sum(a.critical for a in areas.values()) == 3
    assert sum(not a.critical for a in areas.values()) >= 1


def test_dense_layout_has_targets_15_cm_apart():
    _, areas = load(EVAL / "dense-15cm.yaml")
    targets = [a for a in areas.values() if a.name != "rest"]
    assert 4 <= len(targets) <= 7
    for a in targets:
        nearest = min(planar(a, b) for b in targets if b is not a)
        assert nearest == pytest.approx(0.15, abs=1e-9)
    assert any(a.critical for a in targets) and any(not a.critical for a in targets)


@pytest.mark.parametrize(
    ("name", "targets", "spacing_cm"),
    [("table-7.yaml", 7, (14, 18)), ("table-8.yaml", 8, (11, 15))],
)
def test_table_layouts_have_close_critical_targets_around_a_rest_spot(name, targets, spacing_cm):
    """The real operator's sets of issue #6: 7-8 targets 10-20 cm apart, reached from a
    rest spot; every target critical, so every reach out is judged."""
    data, areas = load(EVAL / name)
    rest = areas.pop("rest")
    assert not rest.critical and len(areas) == targets
    assert all(a.critical for a in areas.values())
    low, high = spacing_cm
    for a in areas.values():
        nearest = min(planar(a, b) for b in areas.values() if b is not a)
        assert low / 100 <= nearest <= high / 100, a.name
        assert 0.25 <= planar(a, rest) <= 0.45
    # a seated operator's quick reaches: about 0.3-0.5 s from leaving the rest rim to the
    # target (the noise-free hand; the inner arc of table-8 is a little quicker)
    options = {k: v for k, v in data["sensor"].items() if k != "type"}
    settings = SimulatedOperatorSettings.from_options(options)
    everything = areas | {"rest": rest}
    session = simulate_session(everything, 40, settings.seed, settings, settings.sequence)
    transits = []
    for r in session.reaches:
        if r.origin != "rest":
            continue
        t = np.arange(r.t_start, r.t_end, 0.002)
        inside_rest = [rest.contains(p) for p in session.plan.position(t)]
        inside_target = [areas[r.target].contains(p) for p in session.plan.position(t)]
        left = t[len(inside_rest) - inside_rest[::-1].index(True)]
        transits.append(t[inside_target.index(True)] - left)
    assert 0.25 <= float(np.median(transits)) <= 0.5


@pytest.mark.parametrize("path", LAYOUTS, ids=lambda p: p.name)
def test_layout_sessions_are_short_and_their_tracks_visit_the_intended_areas(path):
    data, areas = load(path)
    options = {k: v for k, v in data["sensor"].items() if k != "type"}
    settings = SimulatedOperatorSettings.from_options(options)
    session = simulate_session(areas, settings.reaches, settings.seed, settings, settings.sequence)
    assert session.times[-1] < 300 and len(session.times) < 8000  # replays in seconds
    assert all(r.clear for r in session.reaches)
    # Every motion class reached more than once, so most reaches are judged.
    classes = {(r.origin, r.target) for r in session.reaches}
    assert len(session.reaches) - len(classes) >= 0.6 * len(session.reaches)
    # The noise-free hand, finely sampled, is only ever in the areas it meant to visit.
    t = np.arange(0.0, session.plan.duration, 0.005)
    names = []
    for p in session.plan.position(t):
        hit = [n for n, a in areas.items() if a.contains(p)]
        if hit and (not names or names[-1] != hit[0]):
            names.append(hit[0])
    assert names == [v.area for v in session.truth]


@pytest.mark.parametrize("path", LAYOUTS, ids=lambda p: p.name)
def test_layouts_validate_against_the_installed_plugins(path):
    workcell = pytest.importorskip("reachflow.workcell")
    from reachflow.host import load_host

    diagnostics = workcell.validate_file(path, load_host(autoload=False))
    assert [d.format() for d in diagnostics] == []
