"""``teach areas``: a simulated operator holds a hand over each spot; the file keeps its layout.

The operator is driven by the prompts, like a person: asked to hold the hand over an
area, it moves there at reaching speed (so the first samples after the prompt are a
moving hand), then holds it with a few millimetres of jitter; every fifth sample is lost
and idle ticks (``None``) come in between.

Tolerance on a taught centre: the jitter is σ = 4 mm per axis; a 2 s hold at 30 Hz with
one sample in five lost averages about 48 positions, a standard error of 0.6 mm, and
writing rounds to the millimetre (±0.5 mm). 3 mm is five standard errors plus rounding,
while averaging any part of the approach (0.6 m/s from 40-70 cm away) would be off by
centimetres.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from reachflow import teach_areas as teach_module
from reachflow.host import PluginHost
from reachflow.samples import HandSample
from reachflow.teach_areas import (
    Measurement,
    NotMeasured,
    TeachAreasError,
    TeachSettings,
    format_metres,
    measure_still_hand,
    teach_areas,
)
from reachflow.workcell import WorkcellInvalid

RATE_HZ = 30.0
HOLD_S = 2.0
TOLERANCE_M = 0.003

WORKCELL = """\
# Bench 3: taught by hand; keep these comments!
reachflow: 1
name:   qc-bench        # odd spacing stays
sensor: {type: simulated-operator, seed: 3, reaches: 14}
x-area: &area {radius: 0.08, height: 0.10}

areas:
  N:   {center: [ 0.30 ,0.00,  0.80 ], <<: *area}   # neutral
  Q1:
    center:            # block style, one number a line
      - 0.8    # x
      - -0.4   # y
      - 0.8
    radius: 0.08
    height: 0.10
    critical: true

  Q2: {center: [0.80, 0.40, 0.80], radius: .08, height: 0.1, critical: true}

# trailing comment, no newline at the end"""

TRUE_SPOTS = {
    "N": (0.312, 0.021, 0.786),
    "Q1": (0.781, -0.412, 0.829),
    "Q2": (0.823, 0.377, 0.811),
}


@pytest.fixture(scope="module")
def host() -> PluginHost:
    host = PluginHost()
    host.load(autoload=False)  # the built-ins: simulated-operator is one
    return host


@pytest.fixture
def workcell(tmp_path: Path) -> Path:
    path = tmp_path / "bench.yaml"
    path.write_bytes(WORKCELL.encode())
    return path


class Operator:
    """Answers prompts and moves a simulated hand where it was asked to hold it."""

    def __init__(self, *, write: str = "y", spots: dict | None = None, noise_m: float = 0.004,
                 seed: int = 7) -> None:
        self.spots = dict(TRUE_SPOTS if spots is None else spots)
        self.write = write
        self.noise_m = noise_m
        self.rng = np.random.default_rng(seed)
        self.prompts: list[str] = []
        self.said: list[str] = []
        self.target = np.array([0.5, 0.0, 0.5])
        self.position = self.target.copy()
        self.speed_m_s = 0.6
        self.drift_m_s = np.zeros(3)
        self.lost_every = 5
        self.on_write = None
        self.answers: dict[str, list[str]] = {}  # prompt start → answers, in order

    def ask(self, prompt: str) -> str:
        self.prompts.append(prompt)
        for start, answers in self.answers.items():
            if prompt.startswith(start) and answers:
                return answers.pop(0)
        if prompt.startswith("Hold your hand still over "):
            name = prompt.removeprefix("Hold your hand still over ").split(",")[0]
            self.target = np.array(self.spots[name], dtype=float)
            return ""
        if prompt.startswith("Write "):
            if self.on_write is not None:
                self.on_write()
            return self.write
        return ""

    def say(self, text: str) -> None:
        self.said.append(text)

    def samples(self, limit_s: float = 600.0) -> Iterator[HandSample | None]:
        dt = 1.0 / RATE_HZ
        for i in range(int(limit_s * RATE_HZ)):
            step = self.target - self.position
            distance = float(np.linalg.norm(step))
            if distance > self.speed_m_s * dt:
                self.position = self.position + step / distance * self.speed_m_s * dt
            else:
                self.position = self.target.copy()
            self.target = self.target + self.drift_m_s * dt
            if i % 3 == 0:
                yield None  # an idle tick of a live source
            if i % self.lost_every == 0:
                yield HandSample(i * dt, None, 0.0)
                continue
            seen = self.position + self.rng.normal(0.0, self.noise_m, 3)
            yield HandSample(i * dt, (float(seen[0]), float(seen[1]), float(seen[2])), 0.9)

    def said_text(self) -> str:
        return "\n".join(self.said)


def run(workcell: Path, operator: Operator, host: PluginHost, **kwargs) -> dict:
    return teach_areas(workcell, operator.samples(), hold_s=kwargs.pop("hold_s", HOLD_S),
                       ask=operator.ask, say=operator.say, host=host, **kwargs)


def expected_text(centres: dict) -> str:
    """The original text with exactly the centre numbers replaced."""
    text = WORKCELL
    f = {name: [format_metres(v) for v in c] for name, c in centres.items()}
    if "N" in f:
        x, y, z = f["N"]
        text = text.replace("[ 0.30 ,0.00,  0.80 ]", f"[ {x} ,{y},  {z} ]")
    if "Q1" in f:
        x, y, z = f["Q1"]
        text = text.replace("- 0.8    # x\n      - -0.4   # y\n      - 0.8\n",
                            f"- {x}    # x\n      - {y}   # y\n      - {z}\n")
    if "Q2" in f:
        x, y, z = f["Q2"]
        text = text.replace("[0.80, 0.40, 0.80], radius: .08",
                            f"[{x}, {y}, {z}], radius: .08")
    return text


def assert_near_truth(centres: dict) -> None:
    for name, centre in centres.items():
        assert np.abs(np.subtract(centre, TRUE_SPOTS[name])).max() <= TOLERANCE_M, name


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name != "bench.yaml")


# ------------------------------------------------------------------ teaching and writing


def test_teaches_every_area_and_changes_only_their_numbers(workcell: Path, host) -> None:
    operator = Operator()
    centres = run(workcell, operator, host)

    assert list(centres) == ["N", "Q1", "Q2"]
    assert_near_truth(centres)
    assert workcell.read_text() == expected_text(centres)
    assert leftovers(workcell.parent) == []
    # Every centre was asked for by name, and one write confirmation.
    holds = [p for p in operator.prompts if p.startswith("Hold your hand")]
    assert [h.split(",")[0][-2:].strip() for h in holds] == ["N", "Q1", "Q2"]
    assert sum(p.startswith("Write 3 area centre(s)") for p in operator.prompts) == 1
    assert "wrote areas.N.center, areas.Q1.center, areas.Q2.center" in operator.said_text()


def test_shows_mean_spread_and_count(workcell: Path, host) -> None:
    operator = Operator()
    run(workcell, operator, host, areas=["Q2"])
    line = next(s for s in operator.said if s.startswith("  Q2: ["))
    # Spread: the 4 mm jitter, shown in centimetres per axis; count: about 48 positions.
    spreads = [float(v) for v in
               line.split("spread (std) ")[1].split(" cm")[0].replace(",", "").split()[1::2]]
    assert all(0.25 <= v <= 0.6 for v in spreads)
    count = int(line.split(" cm, ")[1].split(" samples")[0])
    assert 40 <= count <= 60
    assert "lost" in line


def test_a_subset_in_the_order_given(workcell: Path, host) -> None:
    operator = Operator()
    centres = run(workcell, operator, host, areas=["Q2", "N", "Q2"])
    assert list(centres) == ["Q2", "N"]
    assert_near_truth(centres)
    assert workcell.read_text() == expected_text(centres)
    assert not any("over Q1" in p for p in operator.prompts)


def test_the_rewritten_file_loads_with_the_new_centres(workcell: Path, host) -> None:
    from reachflow.workcell import load_workcell

    centres = run(workcell, Operator(), host)
    loaded = load_workcell(workcell, host)
    for name, centre in centres.items():
        assert loaded.areas[name].center == pytest.approx(centre, abs=1e-12)
    assert loaded.areas["N"].radius == 0.08  # still merged from the anchor


def test_line_endings_and_byte_order_mark_are_kept(tmp_path: Path, host) -> None:
    path = tmp_path / "bench.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + WORKCELL.replace("\n", "\r\n").encode())
    centres = run(path, Operator(), host, areas=["Q1"])
    want = b"\xef\xbb\xbf" + expected_text(centres).replace("\n", "\r\n").encode()
    assert path.read_bytes() == want


# ------------------------------------------------------------------ leaving the file alone


@pytest.mark.parametrize("answer", ["n", "", "no", "yy"])
def test_declining_leaves_the_file_identical(workcell: Path, host, answer: str) -> None:
    before = workcell.read_bytes()
    assert run(workcell, Operator(write=answer), host) == {}
    assert workcell.read_bytes() == before
    assert leftovers(workcell.parent) == []


def test_ctrl_c_leaves_the_file_identical(workcell: Path, host) -> None:
    before = workcell.read_bytes()
    operator = Operator()

    def interrupt() -> None:
        raise KeyboardInterrupt

    operator.on_write = interrupt
    with pytest.raises(KeyboardInterrupt):
        run(workcell, operator, host)
    assert workcell.read_bytes() == before
    assert "interrupted" in operator.said_text()


def test_end_of_input_is_a_no(workcell: Path, host) -> None:
    before = workcell.read_bytes()
    operator = Operator()

    def closed() -> None:
        raise EOFError

    operator.on_write = closed
    assert run(workcell, operator, host) == {}
    assert workcell.read_bytes() == before


def test_an_edit_that_would_be_invalid_is_never_written(workcell: Path, host,
                                                        monkeypatch) -> None:
    # Simulate a broken edit: a number that YAML reads as infinity, which no workcell
    # may hold. The check must catch it before the file is touched.
    monkeypatch.setattr(teach_module, "format_metres", lambda value: "1.0e+999")
    before = workcell.read_bytes()
    with pytest.raises(TeachAreasError, match=r"not written, the edited workcell would be "
                                              r"invalid: .*not a finite number"):
        run(workcell, Operator(), host, areas=["N"])
    assert workcell.read_bytes() == before
    assert leftovers(workcell.parent) == []


def test_a_file_changed_while_teaching_is_not_overwritten(workcell: Path, host) -> None:
    operator = Operator()
    changed = WORKCELL.replace("# trailing comment", "# edited meanwhile")
    operator.on_write = lambda: workcell.write_text(changed)
    with pytest.raises(TeachAreasError, match="changed on disk while teaching"):
        run(workcell, operator, host, areas=["N"])
    assert workcell.read_text() == changed


def test_an_invalid_workcell_is_refused_before_teaching(workcell: Path, host) -> None:
    workcell.write_text(WORKCELL.replace("radius: .08", "radius: -0.08"))
    operator = Operator()
    with pytest.raises(WorkcellInvalid, match=r"areas\.Q2\.radius"):
        run(workcell, operator, host)
    assert operator.prompts == []


def test_an_unknown_area_names_a_close_one(workcell: Path, host) -> None:
    operator = Operator()
    with pytest.raises(TeachAreasError, match=r"no area named 'Q_1'; did you mean 'Q1'\?"):
        run(workcell, operator, host, areas=["Q_1"])
    assert operator.prompts == []


def test_a_centre_shared_through_an_anchor_is_refused_before_teaching(tmp_path: Path,
                                                                       host) -> None:
    path = tmp_path / "bench.yaml"
    shared = WORKCELL.replace("center: [0.80, 0.40, 0.80]", "center: &c [0.80, 0.40, 0.80]")
    path.write_text(shared + "\n  Q3: {center: *c, radius: 0.05, height: 0.1}\n")
    operator = Operator()
    with pytest.raises(TeachAreasError, match=r"bench.yaml:\d+: areas.Q2.center: is written "
                                              "through an anchor"):
        run(path, operator, host, areas=["Q2"])
    assert operator.prompts == []


def test_a_merged_centre_is_refused(tmp_path: Path, host) -> None:
    path = tmp_path / "bench.yaml"
    path.write_text(
        "reachflow: 1\n"
        "sensor: {type: simulated-operator}\n"
        "x-a: &a {center: [0.3, 0.0, 0.8], radius: 0.08, height: 0.1}\n"
        "areas:\n"
        "  N: {<<: *a}\n"
    )
    with pytest.raises(TeachAreasError, match=r"areas.N.center: comes from a merged anchor"):
        run(path, Operator(), host)


# ------------------------------------------------------------------ measuring problems


def test_a_drifting_hand_warns_and_can_be_measured_again(workcell: Path, host) -> None:
    operator = Operator()
    # 3 cm/s: the halves of a 2 s hold are 3 cm apart (warning above 2 cm), while over
    # the 0.5 s stillness window it spreads only 0.4 cm (still, below 1.5 cm).
    operator.drift_m_s = np.array([0.03, 0.0, 0.0])

    def stop_drifting() -> str:
        operator.drift_m_s = np.zeros(3)
        operator.target = np.array(TRUE_SPOTS["N"])
        return "r"

    original_ask = operator.ask

    def ask(prompt: str) -> str:
        if prompt.startswith("Enter: keep it anyway"):
            operator.prompts.append(prompt)
            return stop_drifting()
        return original_ask(prompt)

    operator.ask = ask  # type: ignore[method-assign]
    centres = run(workcell, operator, host, areas=["N"])
    assert "warning: the hand moved about 3." in operator.said_text()
    assert_near_truth(centres)


def test_a_hand_that_never_holds_still_can_be_skipped(workcell: Path, host) -> None:
    before = workcell.read_bytes()
    operator = Operator(noise_m=0.03)  # 3 cm of jitter: never below 1.5 cm spread
    settings = TeachSettings(max_wait_s=3.0)
    assert run(workcell, operator, host, areas=["N"], settings=settings) == {}
    assert "did not hold still within 3 s" in operator.said_text()
    assert workcell.read_bytes() == before


def test_keep_anyway_after_a_warning(workcell: Path, host) -> None:
    operator = Operator()
    operator.lost_every = 2
    settings = TeachSettings(min_samples=40)  # 2 s with half lost gives about 30
    centres = run(workcell, operator, host, areas=["Q1"], settings=settings)
    assert "warning: only" in operator.said_text()
    assert_near_truth(centres)


def test_skip_and_stop(workcell: Path, host) -> None:
    operator = Operator()
    operator.answers = {"Hold your hand still over N": ["s"], "Hold your hand still over Q1": ["q"]}
    before = workcell.read_bytes()
    assert run(workcell, operator, host) == {}
    assert not any("over Q2" in p for p in operator.prompts)
    assert "nothing taught" in operator.said_text()
    assert workcell.read_bytes() == before


def test_holding_over_another_area_warns(workcell: Path, host) -> None:
    spots = dict(TRUE_SPOTS, N=TRUE_SPOTS["Q2"])  # the operator goes to Q2 when asked for N
    operator = Operator(spots=spots)
    operator.answers = {"Enter: keep it anyway": ["s"]}
    assert run(workcell, operator, host, areas=["N"]) == {}
    assert "the hand was inside area Q2" in operator.said_text()


def test_samples_ending_early_is_an_error_and_writes_nothing(workcell: Path, host) -> None:
    operator = Operator()
    before = workcell.read_bytes()
    with pytest.raises(TeachAreasError, match="data ended"):
        teach_areas(workcell, operator.samples(limit_s=1.0), hold_s=HOLD_S, ask=operator.ask,
                    say=operator.say, host=host)
    assert workcell.read_bytes() == before


# ------------------------------------------------------------------ the measurement itself


def test_measurement_mean_and_spread_are_exact_on_known_samples() -> None:
    # Still from the start: x alternates 0.29/0.31 (std exactly 1 cm, below the 1.5 cm of
    # stillness), y and z fixed. 0.5 s to settle, then 1 s held.
    def stream() -> Iterator[HandSample]:
        for i in range(200):
            yield HandSample(i * 0.1, (0.30 + (0.01 if i % 2 else -0.01), 0.2, 0.9))

    m = measure_still_hand(stream(), 1.0)
    # Still at t = 0.5 (six samples 0.0-0.5 span the window); the hold takes t 0.6-1.5:
    # ten samples, five of each x.
    assert m.samples == 10 and m.lost == 0
    assert m.centre == pytest.approx((0.30, 0.2, 0.9), abs=1e-12)
    assert m.std_m == pytest.approx((0.01, 0.0, 0.0), abs=1e-12)
    assert m.warnings == ()
    assert "x 1.0, y 0.0, z 0.0 cm, 10 samples" in m.describe()


def test_measurement_ignores_lost_and_non_finite_samples() -> None:
    def stream() -> Iterator[HandSample | None]:
        for i in range(100):
            t = i * 0.1
            if i % 4 == 1:
                yield HandSample(t, None)
            elif i % 4 == 3:
                yield HandSample(t, (math.nan, 0.0, 0.0))
            else:
                yield None
                yield HandSample(t, (1.0, 2.0, 3.0))

    m = measure_still_hand(stream(), 1.0, TeachSettings(min_still_samples=3))
    assert m.centre == (1.0, 2.0, 3.0)
    assert m.lost > 0 and m.samples > 0


def test_no_data_at_all_gives_up_on_the_wall_clock() -> None:
    now = [0.0]

    def clock() -> float:
        now[0] += 1.0
        return now[0]

    def idle() -> Iterator[None]:
        while True:
            yield None

    with pytest.raises(NotMeasured, match="no data from the sensor for 10 s"):
        measure_still_hand(idle(), 1.0, TeachSettings(wall_clock=clock))


def test_format_metres() -> None:
    assert [format_metres(v) for v in (0.3, -0.0004, 1.23456, -0.4125)] == [
        "0.300", "0.000", "1.235", "-0.412"
    ]
    assert isinstance(Measurement((0, 0, 0), (0, 0, 0), 1, 0).describe(), str)


def test_no_temporary_files_are_left_when_writing(workcell: Path, host) -> None:
    run(workcell, Operator(), host, areas=["N"])
    assert os.listdir(workcell.parent) == ["bench.yaml"]


def test_a_noisy_hold_without_drift_warns_about_the_spread() -> None:
    # Still for the first 0.5 s, then x alternates ±3 cm around 0.30: std 3 cm > 2.5 cm,
    # but both halves of the hold average 0.30, so it is noise, not a drift.
    def stream() -> Iterator[HandSample]:
        for i in range(100):
            x = 0.30 if i <= 5 else 0.30 + (0.03 if i % 2 else -0.03)
            yield HandSample(i * 0.1, (x, 0.0, 0.8))

    m = measure_still_hand(stream(), 2.0)
    assert m.std_m[0] == pytest.approx(0.03, abs=1e-12)
    assert len(m.warnings) == 1 and "spread up to 3.0 cm" in m.warnings[0]
    assert m.centre == pytest.approx((0.30, 0.0, 0.8), abs=1e-12)
