"""``python -m reachflow`` behaves exactly like the ``reachflow`` command."""

from reachflow.cli import main

raise SystemExit(main())
