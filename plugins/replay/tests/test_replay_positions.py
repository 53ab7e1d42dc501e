"""The positions CSV reader: the DESIGN.md contract and its one-line, located errors."""

from __future__ import annotations

from itertools import islice
from pathlib import Path

import pytest
from reachflow_replay.positions import PositionsFile, ScanSummary, Window

from reachflow.components import ComponentError
from reachflow.samples import HandSample


def write(tmp_path: Path, text: str | bytes, name: str = "session.csv") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def reader(path: Path, window: Window | None = None) -> PositionsFile:
    return PositionsFile(path, label=path.name, window=window)


def error_of(path: Path, window: Window | None = None) -> str:
    with pytest.raises(ComponentError) as info:
        list(reader(path, window).samples())
    return str(info.value)


# --------------------------------------------------------------------------- reading


def test_samples_follow_the_file_with_lost_rows_as_none(tmp_path: Path) -> None:
    path = write(tmp_path, "t,x,y,z\n0.0,0.1,0.2,0.8\n0.5,,,\n1.0,0.3,-0.4,0.9\n")
    assert list(reader(path).samples()) == [
        HandSample(0.0, (0.1, 0.2, 0.8)),
        HandSample(0.5, None),
        HandSample(1.0, (0.3, -0.4, 0.9)),
    ]


def test_bom_spaces_blank_lines_and_crlf_are_tolerated(tmp_path: Path) -> None:
    # Spreadsheets write a BOM and CRLF; hand edits leave spaces and blank lines.
    text = "\ufeff t , x ,y,z\r\n0.0, 0.1 ,0.2,0.8\r\n\r\n0.1, , ,\r\n\r\n"
    path = write(tmp_path, text)
    assert list(reader(path).samples()) == [
        HandSample(0.0, (0.1, 0.2, 0.8)),
        HandSample(0.1, None),
    ]


def test_equal_timestamps_are_allowed(tmp_path: Path) -> None:
    path = write(tmp_path, "t,x,y,z\n1.0,0,0,0\n1.0,1,1,1\n")
    assert [s.t for s in reader(path).samples()] == [1.0, 1.0]


def test_window_keeps_samples_between_start_and_end_inclusive(tmp_path: Path) -> None:
    rows = "".join(f"{t},0,0,0\n" for t in (0, 1, 2, 3, 4))
    path = write(tmp_path, "t,x,y,z\n" + rows)
    samples = reader(path, Window(start_s=1, end_s=3)).samples()
    assert [s.t for s in samples] == [1.0, 2.0, 3.0]


def test_nothing_after_the_window_is_read(tmp_path: Path) -> None:
    # Line 4 is broken but lies after end_s: it is never replayed, so it is not an error.
    path = write(tmp_path, "t,x,y,z\n0,0,0,0\n5,0,0,0\nbroken\n")
    assert [s.t for s in reader(path, Window(end_s=1)).samples()] == [0.0]


def test_scan_counts_samples_and_lost_samples_in_the_window(tmp_path: Path) -> None:
    path = write(tmp_path, "t,x,y,z\n0,0,0,0\n1,,,\n2,,,\n3,0,0,0\n4,0,0,0\n")
    assert reader(path).scan() == ScanSummary(samples=5, lost=2, first_t=0.0, last_t=4.0)
    assert reader(path, Window(start_s=1.5)).scan() == ScanSummary(3, 1, 2.0, 4.0)


def test_first_time_is_the_first_sample_inside_the_window(tmp_path: Path) -> None:
    path = write(tmp_path, "t,x,y,z\n10,0,0,0\n11,0,0,0\n12,0,0,0\n")
    assert reader(path).first_time() == 10.0
    assert reader(path, Window(start_s=10.5)).first_time() == 11.0
    assert reader(path, Window(start_s=20)).first_time() is None


def test_samples_stream_lazily_up_to_a_broken_line(tmp_path: Path) -> None:
    # Streaming yields good samples before it reaches the bad line, so it is not a
    # load-everything-first reader.
    path = write(tmp_path, "t,x,y,z\n0,0,0,0\n1,0,0,0\n2,0,0\n")
    stream = reader(path).samples()
    assert [s.t for s in islice(stream, 2)] == [0.0, 1.0]
    with pytest.raises(ComponentError, match=r"^session\.csv:4: "):
        next(stream)


# --------------------------------------------------------------------------- errors


def test_missing_file_names_the_resolved_path(tmp_path: Path) -> None:
    missing = tmp_path / "nowhere" / "session.csv"
    message = error_of(missing)
    assert str(missing) in message
    assert "does not exist" in message


def test_a_folder_instead_of_a_file(tmp_path: Path) -> None:
    assert "is a folder" in error_of(tmp_path)


def test_empty_file(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, ""))
    assert message.startswith("session.csv: the file is empty")
    assert "'t,x,y,z'" in message


def test_wrong_header(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "time,x,y,z\n0,0,0,0\n"))
    assert message == (
        "session.csv:1: header is 'time,x,y,z'; expected 't,x,y,z' as the first line"
    )


def test_missing_header_is_a_wrong_header(tmp_path: Path) -> None:
    assert error_of(write(tmp_path, "0,0,0,0\n")).startswith("session.csv:1: header is '0,0,0,0'")


def test_wrong_column_count(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "t,x,y,z\n0,0,0,0\n1,0,0\n"))
    assert message.startswith("session.csv:3: 3 columns; expected 4 (t,x,y,z)")


def test_bad_number(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "t,x,y,z\n0,0,abc,0\n"))
    assert message == "session.csv:2: y='abc' is not a number"


@pytest.mark.parametrize(
    ("row", "expected"),
    [
        ("0,nan,0,0", "session.csv:2: x=nan is not a finite number"),
        ("0,0,0,-inf", "session.csv:2: z=-inf is not a finite number"),
        ("inf,0,0,0", "session.csv:2: t=inf is not a finite number"),
    ],
)
def test_nan_and_inf_are_refused(tmp_path: Path, row: str, expected: str) -> None:
    assert error_of(write(tmp_path, f"t,x,y,z\n{row}\n")).startswith(expected)


def test_nan_position_suggests_empty_fields(tmp_path: Path) -> None:
    assert "leave x,y,z empty" in error_of(write(tmp_path, "t,x,y,z\n0,nan,0,0\n"))


def test_partly_empty_position(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "t,x,y,z\n0,0,0,0\n1,0.2,,0.8\n"))
    assert message.startswith("session.csv:3: y empty but not all of x,y,z")


def test_empty_time(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "t,x,y,z\n,0,0,0\n"))
    assert message.startswith("session.csv:2: t is empty")


def test_time_going_backwards_names_both_times(tmp_path: Path) -> None:
    # Lines 2..16 hold t = 2.0, 2.1, ..., 3.4; line 17 goes back to 3.2.
    rows = [f"{2.0 + 0.1 * i:.1f},0,0,0" for i in range(15)] + ["3.2,0,0,0"]
    path = write(tmp_path, "t,x,y,z\n" + "\n".join(rows) + "\n")
    assert error_of(path) == (
        "session.csv:17: t=3.2 is earlier than the previous sample (3.4); "
        "timestamps must not go backwards"
    )


def test_line_numbers_count_blank_lines(tmp_path: Path) -> None:
    path = write(tmp_path, "t,x,y,z\n0,0,0,0\n\n\nx,0,0,0\n")
    assert error_of(path).startswith("session.csv:5: t='x' is not a number")


def test_not_utf8(tmp_path: Path) -> None:
    path = write(tmp_path, b"t,x,y,z\n0,0,0,0\n1,\xff\xfe,0,0\n")
    message = error_of(path)
    assert message.startswith("session.csv:")
    assert "not UTF-8" in message


def test_scan_raises_the_same_located_errors(tmp_path: Path) -> None:
    path = write(tmp_path, "t,x,y,z\n0,0,0,0\n1,0,0,0,9\n")
    with pytest.raises(ComponentError, match=r"^session\.csv:3: 5 columns"):
        reader(path).scan()
