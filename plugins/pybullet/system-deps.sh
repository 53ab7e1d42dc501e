#!/usr/bin/env bash
# System packages the pybullet plugin's tests need (Debian/Ubuntu), installed only when
# missing: Xvfb and Mesa's software OpenGL, so `gui: true` (a PyBullet window) is tested
# on a machine without a screen. Running the plugin headless needs none of them.
# Safe to run again: it does nothing when everything is there.
set -euo pipefail

exec "$(dirname "$0")/../../tools/apt-ensure.sh" xvfb xauth libgl1-mesa-dri libglx-mesa0
