"""Run every ``benchmarks/bench_*.py`` in turn; each prints its own figures (``make bench``).

Each runs in a process of its own: memory figures (the replay's resident size) must not
include what an earlier benchmark loaded (torch, MediaPipe), and one benchmark's threads
or imports must not slow the next.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path


def main() -> int:
    here = Path(__file__).parent
    failed = []
    for script in sorted(here.glob("bench_*.py")):
        print(f"\n=== {script.name} ===", flush=True)
        start = time.perf_counter()
        status = subprocess.run([sys.executable, str(script)], check=False).returncode
        if status != 0:
            failed.append(script.name)
        print(f"({script.name}: {time.perf_counter() - start:.1f} s, exit {status})", flush=True)
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
