"""``python -m uamgpr.cli``: the command line."""

from . import main

raise SystemExit(main())
