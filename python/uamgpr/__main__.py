"""``python -m uamgpr``: the command line."""

from .cli import main

raise SystemExit(main())
