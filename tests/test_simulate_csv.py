"""Sessions written as the positions CSV of DESIGN.md, read back exactly."""

from __future__ import annotations

import csv
import os

import numpy as np
import pytest

from reachflow.geometry import Area
from reachflow.simulate import OperatorParams, read_csv, simulate_session, write_csv
from reachflow.simulate.params import Dropout

AREAS = {
    "N": Area("N", (0.30, 0.00, 0.80), 0.08, 0.10),
    "R": Area("R", (0.80, -0.30, 0.80), 0.08, 0.10, critical=True),
}


@pytest.fixture
def session():
    # Plenty of dropouts, so lost rows certainly appear.
    return simulate_session(AREAS, 12, 5, OperatorParams(dropout=Dropout(fraction=0.2)))


def test_the_file_follows_the_contract(tmp_path, session):
    path = write_csv(tmp_path / "session.csv", session)
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t", "x", "y", "z"]
    assert len(rows) == len(session.times) + 1
    lost = session.lost
    assert lost.any() and not lost.all()
    for row, is_lost in zip(rows[1:], lost, strict=True):
        assert len(row) == 4
        float(row[0])
        if is_lost:
            assert row[1:] == ["", "", ""]  # all three empty where the hand was lost
        else:
            assert all(v != "" for v in row[1:])
            [float(v) for v in row[1:]]


def test_round_trip_is_exact(tmp_path, session):
    times, positions = read_csv(write_csv(tmp_path / "s.csv", session))
    assert np.array_equal(times, session.times)
    assert np.array_equal(positions, session.positions, equal_nan=True)


def test_times_increase_and_start_at_zero(tmp_path, session):
    times, _ = read_csv(write_csv(tmp_path / "s.csv", session))
    assert times[0] == 0.0
    assert np.all(np.diff(times) > 0)


def test_writing_replaces_an_existing_file_and_leaves_no_temporary_files(tmp_path, session):
    target = tmp_path / "s.csv"
    target.write_text("old contents\n")
    write_csv(target, session)
    assert target.read_text().startswith("t,x,y,z\n")
    assert os.listdir(tmp_path) == ["s.csv"]


def test_a_missing_folder_is_an_error_and_writes_nothing(tmp_path, session):
    with pytest.raises(FileNotFoundError, match=r"folder .*missing does not exist"):
        write_csv(tmp_path / "missing" / "s.csv", session)
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("time,x,y,z\n0,1,2,3\n", "header"),
        ("t,x,y,z\n0,1,2\n", "expected 4 fields"),
        ("t,x,y,z\n0,1,,3\n", "all given or all empty"),
    ],
)
def test_reading_a_malformed_file_names_the_line(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as info:
        read_csv(path)
    assert "bad.csv:" in str(info.value)
