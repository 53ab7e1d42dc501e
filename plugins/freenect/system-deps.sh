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

missing=()
for package in "${wanted[@]}"; do
  status="$(dpkg-query -W -f='${Status}' "$package" 2>/dev/null || true)"
  [ "$status" = "install ok installed" ] || missing+=("$package")
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "system-deps: all present (${wanted[*]})"
  exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
  echo "system-deps: missing ${missing[*]}, and this is not a Debian-like system:" \
       "install libfreenect (with fakenect), libusb-1.0 and a C compiler yourself" >&2
  exit 1
fi

sudo=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 || {
    echo "system-deps: missing ${missing[*]}; run this script as root" >&2
    exit 1
  }
  sudo=(sudo)
fi

echo "system-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
if ! "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"; then
  # A fresh machine has no package lists yet, or stale ones: fetch them once, then retry.
  "${sudo[@]}" apt-get update
  "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi
