"""The ``replay`` sensor component: registration, options, lifecycle and its clock."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from reachflow_replay import ReplaySource
from replay_rgbd_support import make_source as make_source_and_events

from reachflow.components import ComponentError
from reachflow.host import load_host
from reachflow.samples import HandSample


def make_source(folder: Path, **options: Any) -> ReplaySource:
    """A positions replay whose events nobody reads (see replay_rgbd_support)."""
    return make_source_and_events(folder, **options)[0]


def write_csv(path: Path, rows: list[str]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("t,x,y,z\n" + "".join(row + "\n" for row in rows), encoding="utf-8")
    return path


def test_installed_plugin_provides_the_replay_sensor_type() -> None:
    host = load_host(autoload=True)
    assert host.component_type("sensor", "replay") is ReplaySource
    provider = host.provider("sensor", "replay")
    assert provider is not None
    assert provider.distribution == "reachflow-replay"


def test_positions_resolve_against_the_workcell_folder_not_the_cwd(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    write_csv(tmp_path / "cell" / "data" / "s.csv", ["4.0,0.1,0.2,0.8", "4.5,,,"])
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    source = make_source(tmp_path / "cell", positions="data/s.csv")
    source.open()
    assert list(source.samples()) == [HandSample(4.0, (0.1, 0.2, 0.8)), HandSample(4.5, None)]
    source.close()


def test_open_checks_the_whole_file_before_the_run_starts(tmp_path: Path) -> None:
    # A 30 Hz file broken 50 minutes in: open() must fail, naming the line.
    rows = [f"{i / 30:.4f},0.1,0.2,0.8" for i in range(90_000)]
    rows[89_998] = f"{89_998 / 30:.4f},0.1,oops,0.8"  # row i is on line i + 2
    write_csv(tmp_path / "long.csv", rows)
    source = make_source(tmp_path, positions="long.csv")
    with pytest.raises(ComponentError, match=r"^long\.csv:90000: y='oops' is not a number$"):
        source.open()


def test_open_summarises_the_window(tmp_path: Path) -> None:
    write_csv(tmp_path / "s.csv", ["0,0,0,0", "1,,,", "2,0,0,0", "3,0,0,0"])
    source = make_source(tmp_path, positions="s.csv", start_s=0.5, end_s=2.5)
    source.open()
    assert source.summary is not None
    assert (source.summary.samples, source.summary.lost) == (2, 1)
    assert (source.summary.first_t, source.summary.last_t) == (1.0, 2.0)


def test_an_empty_window_is_an_error_not_a_silent_empty_run(tmp_path: Path) -> None:
    write_csv(tmp_path / "s.csv", ["0,0,0,0", "1,0,0,0"])
    for step in ("open", "make_clock"):
        source = make_source(tmp_path, positions="s.csv", start_s=5)
        with pytest.raises(ComponentError, match=r"^s\.csv has no samples between start_s=5;"):
            getattr(source, step)()


def test_header_only_file_is_an_error(tmp_path: Path) -> None:
    write_csv(tmp_path / "s.csv", [])
    for step in ("open", "make_clock"):  # the run graph asks for the clock before open()
        source = make_source(tmp_path, positions="s.csv")
        with pytest.raises(ComponentError, match=r"^s\.csv has no samples; nothing to replay"):
            getattr(source, step)()


def test_end_before_start_is_an_error(tmp_path: Path) -> None:
    write_csv(tmp_path / "s.csv", ["0,0,0,0"])
    with pytest.raises(ComponentError, match=r"end_s \(1\) is before start_s \(3\)"):
        make_source(tmp_path, positions="s.csv", start_s=3, end_s=1)


def test_clock_starts_at_the_first_sample_of_the_window(tmp_path: Path) -> None:
    write_csv(tmp_path / "s.csv", ["12.5,0,0,0", "13.0,0,0,0", "14.0,0,0,0"])
    opened = make_source(tmp_path, positions="s.csv", start_s=12.8)
    opened.open()
    assert opened.make_clock().now() == 13.0
    # Without open() the clock still knows where the file starts.
    assert make_source(tmp_path, positions="s.csv").make_clock().now() == 12.5


def test_clock_runs_as_fast_as_possible_unless_realtime(tmp_path: Path) -> None:
    write_csv(tmp_path / "s.csv", ["0,0,0,0"])
    fast = make_source(tmp_path, positions="s.csv").make_clock()
    began = time.monotonic()
    fast.advance_to(3600.0)
    assert time.monotonic() - began < 0.5

    paced = make_source(tmp_path, positions="s.csv", realtime=True).make_clock()
    began = time.monotonic()
    paced.advance_to(0.2)
    assert time.monotonic() - began >= 0.19


def test_close_releases_an_unfinished_replay(tmp_path: Path) -> None:
    write_csv(tmp_path / "s.csv", ["0,0,0,0", "1,0,0,0", "2,0,0,0"])
    source = make_source(tmp_path, positions="s.csv")
    source.open()
    stream = source.samples()
    assert next(stream).t == 0.0
    source.close()
    with pytest.raises(StopIteration):
        next(stream)


def test_close_is_safe_after_a_failed_open(tmp_path: Path) -> None:
    source = make_source(tmp_path, positions="missing.csv")
    with pytest.raises(ComponentError, match="does not exist"):
        source.open()
    source.close()


@pytest.mark.parametrize(
    ("options", "valid"),
    [
        ({"positions": "s.csv"}, True),
        ({"positions": "s.csv", "realtime": True, "start_s": 1, "end_s": 2.5}, True),
        ({}, False),
        ({"positions": ""}, False),
        ({"positions": "s.csv", "realtime": "yes"}, False),
        ({"positions": "s.csv", "start_s": "soon"}, False),
    ],
)
def test_options_schema(options: dict[str, Any], valid: bool) -> None:
    validator = jsonschema.Draft202012Validator(ReplaySource.options_schema)
    assert validator.is_valid(options) is valid


def test_options_schema_documents_every_option() -> None:
    properties = ReplaySource.options_schema["properties"]
    assert set(properties) == {
        "positions", "frames", "bag", "realtime", "start_s", "end_s",
        "color_topic", "depth_topic", "camera_info_topic", "slop_s",
    }  # fmt: skip
    assert all(spec.get("description") for spec in properties.values())
