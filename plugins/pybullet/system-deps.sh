#!/usr/bin/env bash
# System packages the pybullet plugin's tests need (Debian/Ubuntu), installed only when
# missing: Xvfb and Mesa's software OpenGL, so `gui: true` (a PyBullet window) is tested
# on a machine without a screen. Running the plugin headless needs none of them.
# Safe to run again: it does nothing when everything is there.
set -euo pipefail

wanted=(xvfb xauth libgl1-mesa-dri libglx-mesa0)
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
       "install Xvfb and a software OpenGL (Mesa) yourself" >&2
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
  "${sudo[@]}" apt-get update
  "${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
fi
