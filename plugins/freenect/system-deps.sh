#!/usr/bin/env bash
# System packages the kinect sensor type needs (Debian/Ubuntu), installed only when missing.
#   libfreenect-dev  headers + libfreenect.so to compile the PyPI `freenect` binding
#                    (pulls libfreenect0.5 and libusb-1.0-0-dev)
#   libusb-1.0-0     USB access at run time
#   libfreenect-bin  fakenect, the replay library the tests run the plugin on
#   gcc, libc6-dev   to compile the binding and the tests' small preload shim
#   python3-dev      Python.h, only when the interpreter given as $PYTHON has none
# Usage: plugins/freenect/system-deps.sh   (PYTHON=.venv/bin/python to check that one)
# Safe to run again: it does nothing when everything is there.
set -euo pipefail

PYTHON="${PYTHON:-python3}"
wanted=(libfreenect-dev libusb-1.0-0 libfreenect-bin gcc libc6-dev)

if command -v "$PYTHON" >/dev/null 2>&1; then
  include="$("$PYTHON" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
  [ -f "$include/Python.h" ] || wanted+=(python3-dev)
fi

exec "$(dirname "$0")/../../tools/apt-ensure.sh" "${wanted[@]}"
