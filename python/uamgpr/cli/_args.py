"""What every command shares: the parser that turns a usage error into one line, the
argument types (each raises ``ArgumentTypeError``; argparse prefixes "argument --name: "),
and the check of a ``--plot`` path."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import NoReturn

from .._io import check_output_file
from ..errors import ParameterError
from ..learn.controllers import CORE_CAPACITY
from ..validation import SEED_MAX

__all__ = [
    "MAX_DURATION_S", "Parser", "UsageError", "check_output_file", "check_plot", "duration_arg", "finite_float_arg",
    "integer_arg", "n_points_arg", "nonnegative_arg", "positive_arg", "seed_arg",
]  # fmt: skip

#: Longest flight ``uamgpr simulate --duration`` accepts (s). A flight keeps about 344
#: bytes per control step (600 s at 1 kHz: 206 MB); fly longer ones from Python.
MAX_DURATION_S = 600.0


class UsageError(Exception):
    """A usage or input error found while parsing (argparse's ``error``)."""


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


def finite_float_arg(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def duration_arg(text: str) -> float:
    value = finite_float_arg(text)
    if not 0.0 < value <= MAX_DURATION_S:
        raise argparse.ArgumentTypeError(
            f"must be > 0 and at most {MAX_DURATION_S:g} s from the command line, got {text!r}"
        )
    return value


def integer_arg(text: str) -> int:
    try:
        return int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def seed_arg(text: str) -> int:
    """A seed of the study, 0 … :data:`uamgpr.validation.SEED_MAX`."""
    value = integer_arg(text)
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"must be an integer in 0 … {SEED_MAX}, got {text!r}")
    return value


def n_points_arg(text: str) -> int:
    value = integer_arg(text)
    if not 1 <= value <= CORE_CAPACITY:
        raise argparse.ArgumentTypeError(
            f"must be from 1 to {CORE_CAPACITY}, got {text!r}: the flight computer's GP holds at most "
            f"{CORE_CAPACITY} points per axis"
        )
    return value


def nonnegative_arg(text: str) -> int:
    value = integer_arg(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def positive_arg(text: str) -> int:
    value = integer_arg(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}")
    return value


def check_plot(plot: str | None, out: Path) -> Path | None:
    if plot is None:
        return None
    from ..study.plotting import figure_format

    figure_format(plot, "--plot")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise ParameterError("--plot", "needs matplotlib: pip install 'uamgpr[plot]'") from None
    path = check_output_file(plot, "--plot")
    same = os.path.realpath(path) == os.path.realpath(out)
    if not same and path.exists() and out.exists():
        same = os.path.samefile(path, out)
    if same:
        raise ParameterError("--plot", f"{plot!r} is the same file as --out: give the figure its own name")
    return path

