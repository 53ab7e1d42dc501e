"""The real-operator evaluation sets in workcells/eval/real/: what makes them usable.

They are derived from the human-assembly recordings by ``tools/human_assembly_eval.py``.
These tests check the properties a judge relies on (valid workcell, areas apart, a clean
replay file, enough judged reaches, none across the gap between two recordings), that the
data's licence travels with it, and, when the source data is present, that the generator
still writes exactly the committed files and that every dwell it found is inside its
area. They check no prediction figure.
"""

from __future__ import annotations

import csv
import itertools
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from reachflow.geometry import Area

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT / "workcells" / "eval" / "real"
DATA = ROOT.parent / "shared" / "data" / "human-assembly"
sys.path.insert(0, str(ROOT / "tools"))

import human_assembly as ha  # noqa: E402
import human_assembly_eval as hae  # noqa: E402

SETS = {
    # name: (side, least judged reaches, least judged reaches to a critical area)
    "real-assembly-h1": ("right", 60, 30),
    "real-assembly-h1-left": ("left", 40, 20),
}
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason=f"source data not at {DATA}")


def load(name: str) -> tuple[dict, dict[str, Area]]:
    data = yaml.safe_load((REAL / f"{name}.yaml").read_text(encoding="utf-8"))
    areas = {
        n: Area(n, tuple(a["center"]), a["radius"], a["height"], a.get("critical", False))
        for n, a in data["areas"].items()
    }
    return data, areas


def read_csv(name: str) -> tuple[np.ndarray, np.ndarray, list[list[str]]]:
    with (REAL / f"{name}.csv").open(newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    body = rows[1:]
    times = np.array([float(r[0]) for r in body])
    points = np.array([[float(v) if v else np.nan for v in r[1:]] for r in body])
    return times, points, rows


def reach_list(times: np.ndarray, points: np.ndarray, areas: dict[str, Area]) -> list[tuple]:
    """(origin, target, t_leave, t_enter) of every reach as DESIGN.md's judge defines it,
    worked out here from the file alone (not with the generator's code)."""
    visits: list[list] = []
    for t, p in zip(times, points, strict=True):
        if np.isnan(p).any():
            continue
        here = next((a.name for a in areas.values() if a.contains(p)), None)
        if here is None:
            continue
        if visits and visits[-1][0] == here:
            visits[-1][2] = t
        else:
            visits.append([here, t, t])
    return [(a[0], b[0], a[2], b[1]) for a, b in itertools.pairwise(visits)]


def judged(reaches: list[tuple]) -> list[tuple]:
    seen, out = set(), []
    for r in reaches:
        if (r[0], r[1]) in seen:
            out.append(r)
        seen.add((r[0], r[1]))
    return out


@pytest.mark.parametrize("name", SETS)
def test_workcell_validates_and_says_what_it_is(name: str):
    from reachflow.host import load_host
    from reachflow.workcell import validate_file

    path = REAL / f"{name}.yaml"
    assert [d.format() for d in validate_file(path, load_host())] == []
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines[0] == "# yaml-language-server: $schema=../../../schemas/workcell.schema.json"
    header = list(itertools.takewhile(lambda line: line.startswith("#"), lines))
    assert len(header) >= 10
    assert any("critical" in line.lower() for line in header)
    data, areas = load(name)
    assert data["sensor"] == {"type": "replay", "positions": f"{name}.csv"}
    assert not {"robot", "task", "joint_states", "motions", "critical_map"} & set(data)
    assert any(a.critical for a in areas.values()) and any(not a.critical for a in areas.values())


@pytest.mark.parametrize("name", SETS)
def test_areas_do_not_overlap_and_leave_a_gap(name: str):
    _, areas = load(name)
    for a, b in itertools.combinations(areas.values(), 2):
        assert not a.overlaps(b), (a.name, b.name)
        beside = a.horizontal_distance(b) - a.radius - b.radius
        above = abs(a.center[2] - b.center[2]) - a.height - b.height
        assert max(beside, above) >= 0.0099, (a.name, b.name)  # jitter cannot hop across


@pytest.mark.parametrize("name", SETS)
def test_replay_file_is_clean(name: str):
    times, points, rows = read_csv(name)
    assert rows[0] == ["t", "x", "y", "z"]
    assert all(len(r) == 4 for r in rows)
    assert np.all(np.diff(times) > 0), "timestamps must increase"
    assert all(all(r[1:]) or not any(r[1:]) for r in rows[1:]), "x,y,z all given or all empty"
    steps = np.diff(times)
    assert np.allclose(steps, 1 / ha.FRAME_RATE_HZ, atol=2e-6)  # one frame each, gaps as lost
    lost = np.isnan(points).any(axis=1)
    assert 0.05 < lost.mean() < 0.2  # the gaps between trials, and a few gated errors
    valid = points[~lost]
    assert np.all(np.abs(valid) < 1.0)  # a seated operator half a metre to a metre away


@pytest.mark.parametrize("name", SETS)
def test_enough_judged_reaches_and_none_across_a_gap(name: str):
    _, least, least_critical = SETS[name]
    _, areas = load(name)
    times, points, _ = read_csv(name)
    reaches = reach_list(times, points, areas)
    counted = judged(reaches)
    assert len(counted) >= least
    assert sum(areas[r[1]].critical for r in counted) >= least_critical
    lost = np.isnan(points).any(axis=1)
    gaps = [(a, n) for a, n in _runs(lost) if n > ha.FRAME_RATE_HZ]  # the 5-s trial gaps
    assert len(gaps) >= 5
    for first, n in gaps:
        start, end = times[first], times[first + n - 1]
        assert not any(r[2] < start and r[3] > end for r in reaches), "a reach spans a gap"


def test_judged_reaches_in_total():
    total = 0
    for name in SETS:
        _, areas = load(name)
        times, points, _ = read_csv(name)
        total += len(judged(reach_list(times, points, areas)))
    assert total >= 40


@pytest.mark.parametrize("name", ["real-assembly-h1"])
def test_reachflow_judge_counts_the_same_reaches(name: str):
    from reachflow.compare import evaluate_workcell
    from reachflow.host import load_host
    from reachflow.workcell import load_workcell

    host = load_host()
    report = evaluate_workcell(load_workcell(REAL / f"{name}.yaml", host), host, ["fused"])
    figures = report["methods"]["fused"]
    _, areas = load(name)
    times, points, _ = read_csv(name)
    reaches = reach_list(times, points, areas)
    assert figures["reaches"] == len(reaches)
    assert figures["judged"] == len(judged(reaches))
    assert figures["critical_reaches"] == sum(areas[r[1]].critical for r in judged(reaches))


def test_licence_travels_with_the_data():
    text = (REAL / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License") and "Intelligent Control Lab" in text
    readme = (REAL / "README.md").read_text(encoding="utf-8")
    assert "f6ed7a4368d914d5455ee656daec0462a1131f3c" in readme
    if DATA.is_dir():
        assert text == (DATA / "LICENSE").read_text(encoding="utf-8")


@needs_data
@pytest.mark.parametrize("name", SETS)
def test_generator_writes_the_committed_files(name: str, tmp_path: Path):
    side = SETS[name][0]
    argv = [str(DATA), "--human", "1", "--side", side, "--name", name, "--out", str(tmp_path)]
    assert hae.main(argv) == 0
    for suffix in (".csv", ".yaml"):
        written = (tmp_path / f"{name}{suffix}").read_bytes()
        assert written == (REAL / f"{name}{suffix}").read_bytes(), suffix


@needs_data
@pytest.mark.parametrize("name", SETS)
def test_every_dwell_of_an_area_lies_inside_it(name: str):
    side = SETS[name][0]
    settings = hae.Settings()
    trials = [t for t in ha.load_trials(DATA, humans=(1,)) if t.usable(side)]
    evalset = hae.build_set(trials, side, name, settings)
    _, areas = load(name)
    assert set(evalset.areas) == set(areas)
    assert len(evalset.dwells) >= settings.min_dwells * len(areas) // 2
    for dwell in evalset.dwells:
        area = areas[dwell.area]
        centre = dwell.centre
        assert area.contains(centre), (dwell.area, centre)
        horizontal = math.dist(centre[:2], area.center[:2])
        assert horizontal <= area.radius - 0.004 and abs(centre[2] - area.center[2]) <= (
            area.height - 0.004
        )
        inside = (evalset.times >= dwell.span_s[0]) & (evalset.times <= dwell.span_s[1])
        samples = evalset.positions[inside]
        samples = samples[ha.valid(samples)]
        assert np.mean([area.contains(p) for p in samples]) >= 0.5


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    return [(int(a), int(b - a)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


# ---------------------------------------------------------------------- the cleaning


def test_gross_errors_are_set_aside_and_real_moves_kept():
    """A spike, most of a second stuck on a fixed spot and a flicker are errors; a fast
    real move (one step longer than the jump threshold) and slow drift are not."""
    rng = np.random.default_rng(1)
    n = 300
    track = np.zeros((n, 3))
    track[:, 2] = 0.7
    track[150:, 0] += 0.12  # a real move ...
    track[148:152, 0] = [0.0, 0.03, 0.09, 0.12]  # ... with one 6-cm step
    track[:, 1] += np.linspace(0, 0.02, n)  # slow drift
    noisy = track + rng.normal(0, 0.0025, track.shape)
    noisy[40] += [0.0, 0.0, 0.4]  # depth spike to the background
    noisy[80:105] = [-0.1, 0.1, 0.5]  # stuck on a fixed spot for 25 frames
    noisy[200:212:2] += [0.0, 0.08, 0.0]  # flicker
    errors = ha.gross_errors(noisy)
    expected = np.zeros(n, dtype=bool)
    expected[[40, *range(80, 105), *range(200, 212, 2)]] = True
    assert np.array_equal(errors, expected)


def test_camera_to_workcell_frame():
    """Optical frame (x right, y down, z depth) -> x forward, y left, z up."""
    point = np.array([[0.1, -0.2, 0.7]])
    assert np.allclose(hae.to_workcell(point), [[0.7, -0.1, 0.2]])
