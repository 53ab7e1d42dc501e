"""``reachflow record``: what a sensor delivers is saved so that a replay gives it back."""

from __future__ import annotations

import numpy as np
import pytest

from reachflow.record import record
from reachflow.sensing import SensingError
from reachflow.simulate.csvfile import read_csv
from reachflow.testing import write_bench_workcell
from reachflow.workcell import load_workcell


def test_a_positions_sensor_is_recorded_as_a_csv_that_replays_to_the_same_samples(
    tmp_path, host
):
    # The bench workcell's sensor is the simulated operator: record 200 of its samples.
    workcell = load_workcell(write_bench_workcell(tmp_path), host)
    out = tmp_path / "recorded.csv"
    result = record(workcell, host, out, max_count=200)
    assert (result.kind, result.count, result.ended_by) == ("positions", 200, "count reached")

    replayed = load_workcell(
        write_bench_workcell(
            tmp_path, sensor=f"sensor: {{type: replay, positions: {out.name}}}", name="r.yaml"
        ),
        host,
    )
    again = tmp_path / "again.csv"
    record(replayed, host, again)
    t1, p1 = read_csv(out)
    t2, p2 = read_csv(again)
    assert len(t1) == 200
    np.testing.assert_array_equal(t1, t2)
    np.testing.assert_array_equal(np.isnan(p1), np.isnan(p2))  # lost samples stay lost
    np.testing.assert_allclose(p1[~np.isnan(p1)], p2[~np.isnan(p2)], atol=1e-5)


def test_duration_counts_the_sensors_own_seconds(tmp_path, host):
    workcell = load_workcell(write_bench_workcell(tmp_path), host)
    result = record(workcell, host, tmp_path / "five.csv", duration_s=5.0)
    times, _ = read_csv(tmp_path / "five.csv")
    assert result.ended_by == "duration reached"
    assert times[-1] - times[0] <= 5.0
    # The simulated operator delivers at least 10 samples a second.
    assert times[-1] - times[0] > 4.5 and len(times) >= 50


def test_an_existing_recording_is_never_overwritten(tmp_path, host):
    workcell = load_workcell(write_bench_workcell(tmp_path), host)
    out = tmp_path / "kept.csv"
    out.write_text("precious\n")
    with pytest.raises(SensingError, match="never overwritten"):
        record(workcell, host, out, max_count=5)
    assert out.read_text() == "precious\n"
