"""``uamgpr reproduce``: the paper's study."""

from __future__ import annotations

import argparse
from typing import Any

from ..learn.controllers import CONTROLLERS, CORE_CAPACITY, describe
from ._args import n_points_arg, seed_arg

__all__ = ["add"]


def _reproduce(args: argparse.Namespace) -> int:
    from ..study import reproduce as study

    figures = not args.no_figures
    study.check_reproduce_arguments(
        args.out, seed=args.seed, n_points=args.n_points, figures=figures, names=("--out", "--seed", "--n-points")
    )
    metrics = study.reproduce(args.out, seed=args.seed, n_points=args.n_points, figures=figures, progress=study.main_progress)
    print(study.write_metrics_markdown(metrics))
    study.main_progress(f"written to {args.out}: metrics.json, metrics.md" + (", figures" if figures else ""))
    return 0


def add(sub: Any) -> None:
    """The ``reproduce`` command."""
    p = sub.add_parser(
        "reproduce",
        help="the paper's study: train the GPs, fly both cases, write figures and metrics",
        description="The paper's study (section 4) and beyond: fly the training data, train one GP per axis "
        "and case, fly case 1, case 2 (±30 % inertia) and disturbance_change (case 1, then a jump to a "
        "disturbance never trained on) with every controller: " + describe(CONTROLLERS) + "; "
        "and write metrics.json, metrics.md and the figures (Fig. 5(a), 5(b), 6, and the same for the new "
        "case) into the directory --out.",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    p.add_argument("--seed", type=seed_arg, default=0, help="seed of the training flights, sampling and restarts (default 0)")
    p.add_argument("--n-points", type=n_points_arg, default=50, metavar="N", help=f"GP training points per axis, 1 to {CORE_CAPACITY} (default 50, the paper's N)")
    p.add_argument("--no-figures", action="store_true", help="metrics only")
    p.set_defaults(func=_reproduce)
