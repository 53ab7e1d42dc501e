"""What a person sees around a run: progress on a terminal, the files it wrote, lost-data
lines that do not flood, and a summary no failing output can hide."""

from __future__ import annotations

import os
import pty
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from reachflow.cli import _TroubleReporter, clip, main
from reachflow.testing import write_bench_workcell


def _run_on_a_terminal(*args: str) -> tuple[int, str, str]:
    """``reachflow ARGS`` with stderr on a pseudo-terminal: (status, stdout, stderr)."""
    exe = shutil.which("reachflow", path=str(Path(sys.executable).parent))
    assert exe
    leader, follower = pty.openpty()
    try:
        proc = subprocess.Popen(
            [exe, *args], stdout=subprocess.PIPE, stderr=follower, text=True,
            env={**os.environ, "COLUMNS": "120"},
        )
        os.close(follower)
        follower = -1
        chunks = []
        while True:
            try:
                data = os.read(leader, 65536)
            except OSError:  # the terminal closed: the process is done with it
                break
            if not data:
                break
            chunks.append(data)
        out = proc.stdout.read() if proc.stdout else ""
        status = proc.wait(timeout=120)
    finally:
        os.close(leader)
        if follower >= 0:
            os.close(follower)
    return status, out, b"".join(chunks).decode(errors="replace")


def test_progress_is_shown_on_a_terminal_and_nowhere_else(tmp_path: Path):
    bench = write_bench_workcell(tmp_path)
    status, out, err = _run_on_a_terminal("run", str(bench))
    assert status == 0, err
    assert "s of data" in err and "run" in err  # the bar: data time covered
    assert "run ended: data ended" in out  # the summary, on stdout, after the bar
    quiet_status, _, quiet_err = _run_on_a_terminal("--quiet", "run", str(bench))
    assert quiet_status == 0 and "s of data" not in quiet_err
    piped = subprocess.run(
        [sys.executable, "-m", "reachflow", "run", str(bench)], capture_output=True, text=True
    )
    assert piped.returncode == 0 and "s of data" not in piped.stderr
    assert "\x1b" not in piped.stderr  # no escape codes in a log


def test_eval_shows_progress_per_method_on_a_terminal(tmp_path: Path):
    bench = write_bench_workcell(tmp_path)
    status, out, err = _run_on_a_terminal("eval", str(bench))
    assert status == 0, err
    assert "eval fused" in err and "eval thesis" in err
    assert "in time" in out


def test_the_run_lists_the_files_it_wrote(tmp_path: Path, capsys):
    bench = write_bench_workcell(
        tmp_path, outputs="  - {type: timeline-plot, path: out/plot.png}\n"
    )
    log = tmp_path / "run.jsonl"
    assert main(["run", str(bench), "--events", str(log)]) == 0
    wrote = [line for line in capsys.readouterr().out.splitlines() if line.startswith("wrote ")]
    assert wrote == [
        f"wrote {tmp_path / 'motions.npz'}",
        f"wrote {tmp_path / 'out' / 'plot.png'}",
        f"wrote {log.resolve()}",
    ]
    for line in wrote:
        assert Path(line.removeprefix("wrote ")).is_file()


def test_an_output_failing_at_the_end_does_not_hide_the_summary(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
):
    import reachflow_plot.render as render

    from reachflow.api import ComponentError

    def broken(*args, **kwargs):
        raise ComponentError("the disk is full")

    monkeypatch.setattr(render, "render_pages", broken)
    bench = write_bench_workcell(tmp_path, outputs="  - {type: timeline-plot, path: p.png}\n")
    log = tmp_path / "run.jsonl"
    assert main(["run", str(bench), "--events", str(log)]) == 1
    captured = capsys.readouterr()
    assert "run ended: data ended" in captured.out  # the summary was printed
    assert f"wrote {log.resolve()}" in captured.out  # and what was written
    assert captured.err.splitlines()[-1] == "reachflow: error: outputs[0]: the disk is full"
    assert log.read_text().splitlines()[-1].startswith('{"t":')


def test_perception_lost_lines_are_aggregated():
    said: list[str] = []
    reporter = _TroubleReporter(said.append)
    for k in range(79):
        t = 10.0 * k
        reporter.reachflow_event({"t": t, "type": "robot", "state": "paused",
                                  "reason": "perception lost: no hand data for 0.5 s"})
        reporter.reachflow_event({"t": t + 1, "type": "robot", "state": "moving",
                                  "reason": "resumed"})
    reporter.finish()
    assert len(said) == 4
    assert said[2].endswith("(further pauses for lost hand data are counted, not shown)")
    assert said[3] == ("reachflow: 76 more robot pauses for lost hand data, the last at "
                       "t=780.00 (79 in all; the event log has each)")


def test_echoed_text_is_cut_and_says_how_long_it_was():
    said: list[str] = []
    reporter = _TroubleReporter(said.append)
    banner = "Connected: Universal Robots Dashboard Server " + "x" * 10_000
    reporter.reachflow_event({"t": 1.0, "type": "robot", "state": "lost", "reason": banner})
    assert len(said) == 1 and len(said[0]) < 400
    assert said[0].endswith("(10,045 characters)")
    assert clip("5" * 5000, 20) == "5" * 20 + "… (5,000 characters)"
