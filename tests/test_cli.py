"""Every command through the installed entry point, as a user runs it."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest

from reachflow.testing import BENCH_WORKCELL as WORKCELL

ROOT = Path(__file__).resolve().parents[1]
EVENTS_SCHEMA = json.loads((ROOT / "schemas" / "events.schema.json").read_text())



def reachflow(*args: str, cwd: Path | None = None, env: dict | None = None):
    exe = shutil.which("reachflow", path=str(Path(sys.executable).parent))
    assert exe, "the reachflow console script is not installed in this environment"
    return subprocess.run(
        [exe, *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=120
    )


@pytest.fixture
def bench(tmp_path: Path) -> Path:
    path = tmp_path / "bench.yaml"
    path.write_text(WORKCELL)
    return path


def test_version_from_the_script_and_from_python_dash_m():
    from reachflow import __version__

    script = reachflow("--version")
    module = subprocess.run(
        [sys.executable, "-m", "reachflow", "--version"], capture_output=True, text=True
    )
    assert script.returncode == module.returncode == 0
    assert script.stdout.strip() == module.stdout.strip() == f"reachflow {__version__}"


def test_help_lists_every_command():
    out = reachflow("--help").stdout
    for command in ("run", "validate", "eval", "plugins", "schema", "simulate"):
        assert command in out


def test_validate_reports_located_errors_and_exits_2(tmp_path: Path, bench: Path):
    radius = tmp_path / "radius.yaml"
    radius.write_text(
        WORKCELL.replace(
            "radius: 0.08, height: 0.10, critical", "radius: -1, height: 0.10, critical", 1
        )
    )
    motion = tmp_path / "motion.yaml"
    motion.write_text(WORKCELL.replace("to_q1: [home, q1]", "to_q1: [home, q1x]"))
    result = reachflow("validate", str(bench), str(radius), str(motion))
    assert result.returncode == 2
    assert f"{bench}: valid" in result.stdout
    lines = result.stderr.strip().splitlines()
    # Q1 is on line 6; its radius value starts at column 45 (counted in WORKCELL).
    assert any(line.startswith(f"{radius}:6:45: areas.Q1.radius:") for line in lines)
    # to_q1 is on line 15; its second joint state starts at column 17.
    assert any(
        line.startswith(f"{motion}:15:17: motions.to_q1[1]:") and "did you mean 'q1'" in line
        for line in lines
    )
    assert "Traceback" not in result.stderr


def test_run_writes_an_event_log_that_matches_the_schema(tmp_path: Path, bench: Path):
    log = tmp_path / "events.jsonl"
    result = reachflow("run", str(bench), "--events", str(log), "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    events = [json.loads(line) for line in log.read_text().splitlines()]
    for event in events:
        jsonschema.validate(event, EVENTS_SCHEMA)
    assert events[-1]["type"] == "summary" and events[-1] == summary
    assert [e["t"] for e in events] == sorted(e["t"] for e in events)
    motions = [e for e in events if e["type"] == "motion"]
    assert len(motions) == summary["reaches"] > 0
    # learnt classes were saved next to the workcell, and a second run starts from them
    assert (tmp_path / "motions.npz").is_file()
    again = json.loads(reachflow("run", str(bench), "--json").stdout)
    assert again["learnt"] == 0 and again["library_classes"] == summary["library_classes"]


def test_no_predict_never_lets_the_operator_pause_the_robot(tmp_path: Path, bench: Path):
    log = tmp_path / "events.jsonl"
    result = reachflow("run", str(bench), "--no-predict", "--events", str(log), "--json")
    assert result.returncode == 0, result.stderr
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert any(e["type"] == "prediction" and e["target"] for e in events)  # still predicts
    paused = [e for e in events if e["type"] == "robot" and e["state"] in ("paused", "stopping")]
    assert all(e["reason"].startswith("shutdown") for e in paused)
    assert json.loads(result.stdout)["stops"] == 0


def test_eval_judges_the_default_and_both_thesis_variants(bench: Path):
    result = reachflow("eval", str(bench), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert list(report["methods"]) == ["fused", "thesis", "thesis-aligned"]
    for figures in report["methods"].values():
        assert 0.0 <= figures["in_time_rate"] <= 1.0
        assert figures["critical_reaches"] > 0
    assert not (bench.parent / "motions.npz").exists()  # eval never touches the library
    text = reachflow("eval", str(bench)).stdout
    assert "fused" in text and "thesis" in text and "in time" in text


def test_plugins_lists_the_builtins_and_the_replay_plugin():
    infos = {p["name"]: p for p in json.loads(reachflow("plugins", "--json").stdout)}
    assert "output:event-log" in infos["builtin"]["component_types"]
    assert infos["replay"]["distribution"] == "reachflow-replay"
    assert "sensor:replay" in infos["replay"]["component_types"]
    text = reachflow("plugins").stdout
    assert "reachflow-replay" in text


def test_schema_is_a_json_schema_that_accepts_the_example_workcells():
    import yaml

    schema = json.loads(reachflow("schema").stdout)
    jsonschema.Draft202012Validator.check_schema(schema)
    examples = [
        *sorted((ROOT / "workcells").glob("*.yaml")),
        *sorted((ROOT / "workcells" / "eval").glob("*.yaml")),
    ]
    assert len(examples) >= 9
    for path in examples:
        jsonschema.validate(yaml.safe_load(path.read_text()), schema)
    # The full validation too (types installed, references), as a user would run it.
    result = reachflow("validate", *map(str, examples))
    assert result.returncode == 0, result.stdout + result.stderr
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"reachflow": 1, "sensor": {"type": "replay"}, "areas": {}}, schema)


def test_simulate_writes_a_positions_csv_the_replay_accepts(tmp_path: Path, bench: Path):
    out = tmp_path / "session.csv"
    result = reachflow("simulate", str(bench), "--out", str(out), "--reaches", "6", "--seed", "1")
    assert result.returncode == 0, result.stderr
    lines = out.read_text().splitlines()
    assert lines[0] == "t,x,y,z" and len(lines) > 50
    replay = tmp_path / "replay.yaml"
    replay.write_text(
        WORKCELL.replace(
            "sensor: {type: simulated-operator, seed: 3, reaches: 14}",
            "sensor: {type: replay, positions: session.csv}",
        ).replace("prediction: {library: motions.npz}", "prediction: {learn: frozen}")
    )
    run = reachflow("run", str(replay), "--json")
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["reaches"] == 6


def test_a_disabled_plugin_makes_its_types_unknown(bench: Path, tmp_path: Path):
    replay = tmp_path / "replay.yaml"
    replay.write_text(
        WORKCELL.replace(
            "sensor: {type: simulated-operator, seed: 3, reaches: 14}",
            "sensor: {type: replay, positions: session.csv}",
        )
    )
    blocked = reachflow("--no-plugin", "replay", "validate", str(replay))
    assert blocked.returncode == 2
    assert "unknown sensor type 'replay'" in blocked.stderr
    env = {**os.environ, "REACHFLOW_DISABLE_PLUGIN_AUTOLOAD": "1"}
    assert reachflow("validate", str(replay), env=env).returncode == 2
    assert reachflow("validate", str(bench), env=env).returncode == 0


def test_a_missing_file_is_one_line_not_a_traceback(tmp_path: Path):
    result = reachflow("run", str(tmp_path / "nope.yaml"))
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "nope.yaml" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_debug_shows_the_traceback(tmp_path: Path):
    result = reachflow("--debug", "run", str(tmp_path / "nope.yaml"))
    assert result.returncode != 0 and "Traceback" in result.stderr


def test_lost_hand_data_pauses_the_robot_and_says_so(tmp_path: Path):
    rows = ["t,x,y,z"]
    for i in range(80):  # 8 s at 10 Hz: hand resting in N, lost from 3 s to 5 s
        t = i * 0.1
        rows.append(f"{t:.1f},,," if 3.0 <= t < 5.0 else f"{t:.1f},0.3,0.0,0.8")
    (tmp_path / "gap.csv").write_text("\n".join(rows) + "\n")
    workcell = tmp_path / "gap.yaml"
    workcell.write_text(
        WORKCELL.replace(
            "sensor: {type: simulated-operator, seed: 3, reaches: 14}",
            "sensor: {type: replay, positions: gap.csv}",
        ).replace("speed: 1.0}", "speed: 0.2}")
    )
    log = tmp_path / "events.jsonl"
    result = reachflow("run", str(workcell), "--events", str(log))
    assert result.returncode == 0, result.stderr
    assert "robot paused, perception lost: no hand data for 0.5 s" in result.stderr
    robot = [json.loads(line) for line in log.read_text().splitlines()]
    robot = [e for e in robot if e["type"] == "robot"]
    lost = next(e for e in robot if e["reason"].startswith("perception lost: no hand"))
    # the last sample before the gap is at 2.9 s; 0.5 s later the robot is told to stop
    assert lost["t"] == pytest.approx(3.4, abs=0.01)
    assert lost["state"] in ("stopping", "paused")
    resumed = [e for e in robot if e["t"] > 5.0 and e["state"] == "moving"]
    assert resumed and resumed[0]["t"] >= 5.0 + 0.5  # resume timer after the data came back


def test_compare_runs_with_and_without_prediction_from_the_same_start(tmp_path: Path, bench: Path):
    log = tmp_path / "events.jsonl"
    result = reachflow("run", str(bench), "--compare", "--events", str(log), "--json")
    assert result.returncode == 0, result.stderr
    both = json.loads(result.stdout)
    predict, baseline = both["predict"], both["no_predict"]
    assert predict["predict"] is True and baseline["predict"] is False
    assert baseline["stops"] == 0 and predict["stops"] > 0
    # same data, same start: the operator's side of both runs is identical
    assert predict["reaches"] == baseline["reaches"] and predict["samples"] == baseline["samples"]
    assert predict["learnt"] == baseline["learnt"] > 0  # both learnt from the same empty start
    assert log.is_file() and (tmp_path / "events-no-predict.jsonl").is_file()
    assert not (tmp_path / "motions.npz").exists()  # the library file is read, not written
    text = reachflow("run", str(bench), "--compare").stdout
    assert "with prediction" in text and "without" in text


def test_record_saves_the_sensors_samples_as_a_replayable_csv(tmp_path: Path, bench: Path):
    out = tmp_path / "session.csv"
    result = reachflow("record", str(bench), str(out), "--count", "50")
    assert result.returncode == 0, result.stderr
    assert "recorded 50 samples" in result.stdout and "count reached" in result.stdout
    lines = out.read_text().splitlines()
    assert lines[0] == "t,x,y,z" and len(lines) == 51
    again = reachflow("record", str(bench), str(out), "--count", "5")
    assert again.returncode == 1 and "never overwritten" in again.stderr


def test_teach_areas_writes_the_held_positions_into_the_workcell(tmp_path: Path):
    # The hand holds still over two new spots, 3 s each, with 3 mm jitter, moving between
    # them; teaching N then Q1 from that replay must find both spots to within a few mm.
    # A replay does not skip what the hand did between prompts, so the first try at Q1
    # starts on the rest of the hold at N and catches the move: the command warns that
    # the hand moved, and the operator measures again ("r").
    import numpy as np

    rng = np.random.default_rng(1)
    spots = {"N": (0.33, 0.02, 0.81), "Q1": (0.78, -0.37, 0.79)}
    rows = ["t,x,y,z"]
    t = 0.0
    for a, b in (("N", "N"), ("N", "Q1"), ("Q1", "Q1")):
        for s in np.linspace(0.0, 1.0, 90 if a == b else 30, endpoint=False):
            p = np.array(spots[a]) + s * (np.array(spots[b]) - np.array(spots[a]))
            if a == b:
                p = p + rng.normal(0.0, 0.003, 3)
            rows.append(f"{t:.4f},{p[0]:.5f},{p[1]:.5f},{p[2]:.5f}")
            t += 1 / 30
    (tmp_path / "hold.csv").write_text("\n".join(rows) + "\n")
    cell = tmp_path / "cell.yaml"
    original = WORKCELL.replace(
        "sensor: {type: simulated-operator, seed: 3, reaches: 14}",
        "sensor: {type: replay, positions: hold.csv}  # the held hand",
    )
    cell.write_text(original)
    result = subprocess.run(
        [shutil.which("reachflow", path=str(Path(sys.executable).parent)), "teach", "areas",
         str(cell), "--area", "N", "--area", "Q1", "--hold", "1.5"],
        input="\n\nr\n\ny\n", capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "the hand moved" in result.stdout and "wrote areas.N.center, areas.Q1.center" in (
        result.stdout
    )
    text = cell.read_text()
    assert "# the held hand" in text  # comments survive the edit
    from reachflow.host import load_host
    from reachflow.workcell import load_workcell

    taught = load_workcell(cell, load_host()).areas
    for name, spot in spots.items():
        assert taught[name].center == pytest.approx(spot, abs=0.004)
    assert taught["Q2"].center == (0.80, 0.40, 0.80)  # not taught, not touched


def test_fits_in_a_child_process_on_request(tmp_path: Path, bench: Path):
    """`--fits process` sends learning's fits to a child process (off the sample
    thread's GIL) once it has started (a run never waits for its start, so a session
    this short may finish first: test_learner_process.py checks the fits there); the
    events are the same as with the fits on the thread."""
    on_thread, in_child = tmp_path / "thread.jsonl", tmp_path / "child.jsonl"
    first = reachflow("run", str(bench), "--fresh", "--events", str(on_thread), "--json")
    second = reachflow(
        "run", str(bench), "--fresh", "--fits", "process", "--events", str(in_child), "--json"
    )
    assert first.returncode == 0 and second.returncode == 0, second.stderr
    thread_summary, child_summary = json.loads(first.stdout), json.loads(second.stdout)
    assert "fits_in_child" not in thread_summary
    assert child_summary["fits_in_child"] >= 0
    strip = lambda text: [  # noqa: E731
        line for line in text.splitlines() if '"type":"summary"' not in line
    ]
    assert strip(in_child.read_text()) == strip(on_thread.read_text())
