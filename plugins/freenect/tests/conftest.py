"""Fixtures for the kinect tests: fakenect, its preload shim, and a subprocess runner.

A test that needs fakenect FAILS (not skips) when it is missing: CI installs it with
plugins/freenect/system-deps.sh, and a silently skipped sensor test proves nothing.
"""

from __future__ import annotations

import glob
import importlib.util
import os
import shutil
import subprocess
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
SHIM_SOURCE = TESTS / "fakenect_shim.c"
FIX = "run plugins/freenect/system-deps.sh, then pip install -e plugins/freenect"
FAKENECT_GLOBS = (
    "/usr/lib/*/fakenect/libfreenect.so.0*",
    "/usr/lib/fakenect/libfreenect.so.0*",
    "/usr/local/lib*/fakenect/libfreenect.so.0*",
)


def find_fakenect() -> Path | None:
    """The folder of fakenect's libfreenect (what the `fakenect` script puts first)."""
    for pattern in FAKENECT_GLOBS:
        found = sorted(glob.glob(pattern))
        if found:
            return Path(found[0]).parent
    return None


@pytest.fixture(scope="session")
def fakenect_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """Environment for a subprocess whose `freenect` binding loads fakenect."""
    library = find_fakenect()
    if library is None:
        pytest.fail(f"fakenect (libfreenect-bin) is not installed: {FIX}", pytrace=False)
    if importlib.util.find_spec("freenect") is None:
        pytest.fail(f"the freenect binding is not installed: {FIX}", pytrace=False)
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        pytest.fail(f"no C compiler to build the fakenect shim: {FIX}", pytrace=False)
    shim = tmp_path_factory.mktemp("fakenect-shim") / "fakenect_shim.so"
    subprocess.run(
        [compiler, "-shared", "-fPIC", "-O2", "-o", str(shim), str(SHIM_SOURCE)],
        check=True,
        capture_output=True,
        timeout=60,
    )
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        p for p in (str(library), env.get("LD_LIBRARY_PATH", "")) if p
    )
    env["LD_PRELOAD"] = " ".join(p for p in (str(shim), env.get("LD_PRELOAD", "")) if p)
    env.pop("FAKENECT_PATH", None)
    return env
