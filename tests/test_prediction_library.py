"""Persistence of the motion library: round trip, and refusal of every bad file."""

from __future__ import annotations

import functools
import json
import os
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from test_prediction_support import builtins, feed, layout, reach

from reachflow.prediction import LibraryError, MotionLibrary, make_predictor
from reachflow.workcell.model import PredictionConfig

HOST = builtins()


@functools.cache
def trained(method: str):  # type: ignore[no-untyped-def]
    """A predictor that learnt a few motions (cached: learning is the slow part)."""
    p = make_predictor(HOST, PredictionConfig(method=method), layout(), seed=1)
    areas = layout()
    for i, (o, t) in enumerate([("N", "A"), ("N", "B"), ("A", "N"), ("N", "A")]):
        times, positions = reach(areas, o, t, noise_m=0.005, seed=50 + i)
        p.learn(o, t, times, positions)
    return p


def decisions(p, origin="N", target="B", seed=77):  # type: ignore[no-untyped-def]
    times, positions = reach(layout(), origin, target, noise_m=0.01, seed=seed)
    return feed(p, origin, times, positions)


@pytest.mark.parametrize("method", ["thesis", "fused"])
def test_round_trip_gives_identical_predictions(tmp_path, method):
    path = tmp_path / "motions.npz"
    p = make_predictor(HOST, PredictionConfig(method=method), layout(), seed=1)
    for c in trained(method).library:
        p.library.put(c)
    assert p.library.dirty
    p.library.save(path)
    assert not p.library.dirty
    loaded = make_predictor(HOST, PredictionConfig(method=method, library=path), layout(), seed=1)
    assert not loaded.library.dirty
    assert {c.key for c in loaded.library} == {c.key for c in p.library}
    for c in p.library:
        twin = loaded.library.get(*c.key)
        assert twin.reaches == c.reaches
        np.testing.assert_array_equal(
            twin.mixture.precisions_cholesky, c.mixture.precisions_cholesky
        )
        assert len(twin.demonstrations) == len(c.demonstrations)
    for o, t in [("N", "B"), ("N", "A"), ("A", "N")]:
        assert decisions(loaded, o, t) == decisions(p, o, t)


def test_save_is_atomic_and_leaves_no_temp_files(tmp_path):
    path = tmp_path / "sub" / "motions.npz"
    p = trained("fused")
    p.library.save(path)
    first = path.read_bytes()
    p.library.save(path)
    assert sorted(os.listdir(path.parent)) == ["motions.npz"]
    assert path.read_bytes() == first  # same content, deterministic


def test_missing_library_file_starts_empty(tmp_path):
    p = make_predictor(HOST, PredictionConfig(library=tmp_path / "new.npz"), layout())
    assert len(p.library) == 0


def assert_refused(path: Path, fragment: str, method: str = "fused") -> None:
    with pytest.raises(LibraryError) as info:
        make_predictor(HOST, PredictionConfig(method=method, library=path), layout())
    message = str(info.value)
    assert str(path) in message and fragment in message and "\n" not in message


def test_truncated_file_is_refused(tmp_path):
    path = tmp_path / "motions.npz"
    trained("fused").library.save(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    assert_refused(path, "delete the file")


def test_garbage_and_empty_files_are_refused(tmp_path):
    path = tmp_path / "motions.npz"
    path.write_bytes(b"this is not a zip at all")
    assert_refused(path, "not an .npz archive")
    path.write_bytes(b"")
    assert_refused(path, "empty or truncated")


def test_foreign_npz_is_refused(tmp_path):
    path = tmp_path / "motions.npz"
    np.savez(path, weights=np.ones(3))
    assert_refused(path, "not a reachflow motion library")
    np.savez(path, header=np.array(json.dumps({"format": "something-else", "version": 1})))
    assert_refused(path, "not a reachflow motion library")
    np.save(tmp_path / "bare.npy", np.ones(3))
    assert_refused(tmp_path / "bare.npy", "not a reachflow motion library")
    (tmp_path / "pickle.npz").write_bytes(b"\x80\x04\x95 pickled bytes")
    assert_refused(tmp_path / "pickle.npz", "not an .npz archive")


def test_object_arrays_are_never_unpickled(tmp_path):
    path = tmp_path / "motions.npz"
    np.savez(path, header=np.array([{"format": "reachflow-motion-library"}], dtype=object))
    assert_refused(path, "pickled")


def test_pickled_class_array_inside_a_valid_library_is_refused(tmp_path):
    path = tmp_path / "motions.npz"
    trained("fused").library.save(path)
    with np.load(path) as npz:
        members = {k: npz[k] for k in npz.files}
    members["c0_weights"] = np.array([0.5, 0.5], dtype=object)
    np.savez(path, **members)
    assert_refused(path, "pickled")


def test_other_method_is_refused(tmp_path):
    path = tmp_path / "motions.npz"
    trained("thesis").library.save(path)
    assert_refused(path, "learnt by prediction method 'thesis'", method="fused")


def test_changed_or_renamed_areas_are_refused(tmp_path):
    path = tmp_path / "motions.npz"
    trained("fused").library.save(path)
    moved = layout()
    moved["A"] = replace(moved["A"], center=(0.76, -0.35, 0.8))
    with pytest.raises(LibraryError, match="different area 'A'"):
        MotionLibrary.load(path, moved)
    renamed = {("Z" if k == "C" else k): v for k, v in layout().items()}
    with pytest.raises(LibraryError, match=r"C no longer in the workcell; new area\(s\) Z"):
        MotionLibrary.load(path, renamed)
    # marking an area critical changes no geometry: still loads
    flagged = layout()
    flagged["C"] = replace(flagged["C"], critical=True)
    assert len(MotionLibrary.load(path, flagged)) == 3


def test_newer_format_version_is_refused(tmp_path):
    path = tmp_path / "motions.npz"
    trained("fused").library.save(path)
    with np.load(path) as npz:
        members = {k: npz[k] for k in npz.files}
    header = json.loads(str(members["header"]))
    header["version"] = 99
    members["header"] = np.array(json.dumps(header))
    np.savez(path, **members)
    assert_refused(path, "format version 99 is not supported")


@pytest.mark.parametrize(
    "spoil",
    [
        lambda m: m.pop("c1_means"),
        lambda m: m.__setitem__("c0_weights", np.array([0.5, 0.4])),
        lambda m: m.__setitem__("c0_means", np.full_like(m["c0_means"], np.nan)),
        lambda m: m.__setitem__("c0_precisions_cholesky", m["c0_precisions_cholesky"][:, :2]),
        lambda m: m.__setitem__("c0_weights", m["c0_weights"].astype(np.int64)),
    ],
)
def test_inconsistent_class_arrays_are_refused_whole(tmp_path, spoil):
    path = tmp_path / "motions.npz"
    trained("fused").library.save(path)
    with np.load(path) as npz:
        members = {k: npz[k] for k in npz.files}
    spoil(members)
    np.savez(path, **members)
    assert_refused(path, "damaged")


def test_written_file_is_a_plain_zip_of_npy_members(tmp_path):
    path = tmp_path / "motions.npz"
    trained("fused").library.save(path)
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    assert "header.npy" in names and all(n.endswith(".npy") for n in names)
    with np.load(path, allow_pickle=False) as npz:
        assert all(npz[k].dtype != object for k in npz.files)
