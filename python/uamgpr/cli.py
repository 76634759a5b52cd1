"""The ``uamgpr`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import scenarios
from .errors import UamgprError
from .simulation import simulate


def _simulate(args: argparse.Namespace) -> int:
    scenario = scenarios.get(args.scenario)
    if args.duration is not None:
        scenario = scenario.with_(duration=args.duration)
    if args.allocation is not None:
        scenario = scenario.with_(allocation=args.allocation)
    result = simulate(scenario)
    path = result.save(args.out)
    print(f"{scenario.name}: {len(result.t)} steps written to {path}")
    if args.plot:
        from .plotting import plot_attitude

        print(f"plot written to {plot_attitude(result, args.plot)}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from .reproduce import main_progress, reproduce, write_metrics_markdown

    metrics = reproduce(args.out, seed=args.seed, n_points=args.n_points, figures=not args.no_figures, progress=main_progress)
    print(write_metrics_markdown(metrics))
    main_progress(f"written to {args.out}: metrics.json, metrics.md" + ("" if args.no_figures else ", figures"))
    return 0


def _list(_: argparse.Namespace) -> int:
    for name in scenarios.names():
        print(f"{name:16s} {scenarios.get(name).description}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``uamgpr`` command."""
    parser = argparse.ArgumentParser(prog="uamgpr", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("simulate", help="fly a named scenario and save its time histories")
    p.add_argument("scenario", choices=scenarios.names())
    p.add_argument("--out", required=True, help="output .npz file")
    p.add_argument("--plot", help="also write a PNG of attitude against command")
    p.add_argument("--duration", type=float, help="override the duration (s)")
    p.add_argument("--allocation", choices=("saturation_aware", "pseudo_inverse"))
    p.set_defaults(func=_simulate)

    p = sub.add_parser("reproduce", help="the paper's study: train the GPs, fly both cases, write figures and metrics")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--seed", type=int, default=0, help="seed of the training flights, sampling and restarts")
    p.add_argument("--n-points", type=int, default=50, help="GP training points per axis (paper: 50)")
    p.add_argument("--no-figures", action="store_true", help="metrics only")
    p.set_defaults(func=_reproduce)

    p = sub.add_parser("list", help="list the named scenarios")
    p.set_defaults(func=_list)

    args = parser.parse_args(argv)
    try:
        code: int = args.func(args)
    except UamgprError as err:
        print(f"uamgpr: error: {err}", file=sys.stderr)
        return 2
    return code


if __name__ == "__main__":
    sys.exit(main())
