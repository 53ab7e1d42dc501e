#!/usr/bin/env bash
# System packages the zenoh plugin's tests need (Debian/Ubuntu), installed only when missing.
#   chromium  the headless browser the monitor page's test loads the page in (driven by
#             playwright with /usr/bin/chromium as its executable: playwright's own
#             browser download is never used)
# The plugin itself needs nothing from the system: eclipse-zenoh, starlette and uvicorn
# are wheels.
# Usage: plugins/zenoh/system-deps.sh    Safe to run again.
set -euo pipefail
exec "$(dirname "$0")/../../tools/apt-ensure.sh" chromium
