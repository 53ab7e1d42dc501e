"""Write the options tables of docs/ and plugins/*/README.md from the Settings declarations.

Each table sits between ``<!-- options: KIND TYPE [OPTION] -->`` and ``<!-- /options -->``
(see reachflow/settings_docs.py); everything outside the markers is left as it is.
Run it after changing an option; tests/test_docs_options.py fails until you do.

    .venv/bin/python tools/options_tables.py           # rewrite the tables in place
    .venv/bin/python tools/options_tables.py --check   # list the files that differ
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from reachflow.host import load_host
from reachflow.settings_docs import doc_files, render_tables

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if stale")
    args = parser.parse_args(argv)
    host = load_host()
    stale = []
    for path in doc_files(ROOT):
        text = path.read_text(encoding="utf-8")
        rendered = render_tables(text, host)
        if rendered != text:
            stale.append(path.relative_to(ROOT))
            if not args.check:
                path.write_text(rendered, encoding="utf-8")
    for path in stale:
        print(f"{'stale' if args.check else 'rewrote'}: {path}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
