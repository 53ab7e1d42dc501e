"""What native libraries print goes to logging, not between reachflow's own lines."""

from __future__ import annotations

import logging
import os
import subprocess
import sys

import pytest

from reachflow.api import native_output_to_log


def test_what_c_code_writes_to_stderr_is_logged_at_debug(capfd, caplog):
    caplog.set_level(logging.DEBUG, logger="some_plugin")
    with native_output_to_log("some_plugin"):
        os.write(2, b"RTDE: boost::system::system_error: Connection refused\n")
    assert capfd.readouterr().err == ""
    assert [r.getMessage() for r in caplog.records] == [
        "RTDE: boost::system::system_error: Connection refused"
    ]
    os.write(2, b"after\n")  # stderr is back
    assert capfd.readouterr().err == "after\n"


def test_the_descriptor_comes_back_after_an_error(capfd):
    with pytest.raises(RuntimeError), native_output_to_log("some_plugin"):
        os.write(2, b"noise\n")
        raise RuntimeError("the library failed")
    os.write(2, b"visible\n")
    assert capfd.readouterr().err == "visible\n"


def test_pybullets_build_line_stays_off_stderr():
    pytest.importorskip("pybullet")
    code = (
        "from reachflow.api import native_output_to_log\n"
        "with native_output_to_log('reachflow_pybullet'):\n"
        "    import pybullet\n"
    )
    plain = subprocess.run([sys.executable, "-c", "import pybullet"], capture_output=True,
                           text=True)
    quiet = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert "pybullet build time" in plain.stderr + plain.stdout  # what the test is about
    assert quiet.returncode == 0
    assert "pybullet build time" not in quiet.stderr + quiet.stdout
