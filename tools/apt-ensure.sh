#!/usr/bin/env bash
# Install the Debian/Ubuntu packages named as arguments, only those that are missing.
# The plugins' system-deps.sh scripts say which packages they need and why, then call this.
# Safe to run again: it does nothing when everything is there.
set -euo pipefail

missing=()
for package in "$@"; do
  status="$(dpkg-query -W -f='${Status}' "$package" 2>/dev/null || true)"
  [ "$status" = "install ok installed" ] || missing+=("$package")
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "system-deps: all present ($*)"
  exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
  echo "system-deps: missing ${missing[*]}, and this is not a Debian-like system:" \
       "install their equivalents yourself" >&2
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
