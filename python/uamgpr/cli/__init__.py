"""The ``uamgpr`` command line.

Every usage or input error (a bad option, a path that cannot be written, a model file
that cannot be read) is one line on stderr, ``uamgpr: error: ...``, and exit status 2,
found before any training or flying; nothing is left behind. A failure while writing
after the work (disk full) is one line too, with status 1. Outputs are written
atomically with the user's umask (:mod:`uamgpr._io`).

The commands follow the package's topics: :mod:`~uamgpr.cli.study` (``reproduce``),
:mod:`~uamgpr.cli.sim` (``simulate``, ``scenarios``), :mod:`~uamgpr.cli.campaign`
(``campaign ...``), :mod:`~uamgpr.cli.firmware` (``export``, ``fmu``, ``upgrade-model``); what
they share is :mod:`~uamgpr.cli._args`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from ..errors import UamgprError
from . import campaign, firmware, sim, study
from ._args import MAX_DURATION_S, Parser, UsageError
from .sim import CONTROLLERS

__all__ = ["CONTROLLERS", "MAX_DURATION_S", "main"]

_DESCRIPTION = (
    "GPR-compensated attitude autopilot for an octa-rotor air taxi, after Yoon, Lee & Tahk, "
    "CEAS EuroGNC 2022. 'reproduce' runs the paper's study (trains the GPs, flies cases 1 and 2 "
    "with every controller, writes figures and metrics); 'simulate' flies one named scenario; "
    "'scenarios' lists the named scenarios; 'simulate' also flies a scenario file (.toml); 'campaign' runs "
    "Monte Carlo campaigns of dispersed flights."
)
_EPILOG = (
    "examples: uamgpr reproduce --out results | uamgpr simulate case1 --out c1.npz --plot c1.png "
    "--controller gpr | uamgpr scenarios"
)


def _version() -> str:
    try:
        from importlib.metadata import PackageNotFoundError, version
    except ImportError:  # pragma: no cover
        return "unknown"
    try:
        return version("uamgpr")
    except PackageNotFoundError:
        return "unknown"


def _parser() -> tuple[Parser, str]:
    """The parser, and its commands as the usage line lists them."""
    parser = Parser(prog="uamgpr", description=_DESCRIPTION, epilog=_EPILOG)
    parser.add_argument("--version", action="version", version=f"uamgpr {_version()}")
    sub = parser.add_subparsers(dest="command")
    study.add(sub)
    study.add_study(sub)
    sim.add(sub)
    campaign.add(sub)
    firmware.add(sub)
    sub.metavar = "{" + ",".join(sub.choices) + "}"
    return parser, sub.metavar


def _parse(argv: Sequence[str] | None) -> object:
    """The parsed arguments; an unknown option is named even when no command is given
    (argparse would only say that a command is required)."""
    parser, commands = _parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    if args.command is None:
        parser.error(f"a command is required: one of {commands}")
    return args


def _fail(message: str, code: int) -> int:
    print(f"uamgpr: error: {' '.join(str(message).splitlines())}", file=sys.stderr)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``uamgpr`` command; returns the exit status (``--help`` and
    ``--version`` exit through ``SystemExit(0)``)."""
    try:
        args = _parse(argv)
        code: int = args.func(args)  # type: ignore[attr-defined]
    except (UsageError, UamgprError) as err:
        return _fail(str(err), 2)
    except OSError as err:
        where = f" {err.filename!r}" if err.filename else ""
        return _fail(f"cannot write or read{where}: {err.strerror or err}", 1)
    except KeyboardInterrupt:
        return _fail("interrupted", 130)
    return code


