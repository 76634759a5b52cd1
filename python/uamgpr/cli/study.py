"""``uamgpr reproduce`` (the paper's study) and ``uamgpr study`` (the survey of every named
scenario with every controller over seeds)."""

from __future__ import annotations

import argparse
from typing import Any

from ..learn.controllers import CONTROLLERS, CORE_CAPACITY, describe
from ._args import n_points_arg, seed_arg

__all__ = ["add", "add_study", "seeds_arg"]


#: What a training run reports for each model whose fit ended at a hyperparameter bound.
_AT_A_BOUND = "GP at a bound:"
#: The controllers of the summary ``reproduce`` prints (metrics.md has them all).
_SUMMARY = ("baseline", "observer_fast", "indi", "gpr", "hybrid_indi", "truth")


def _summary(metrics: dict[str, Any]) -> str:
    """A few lines: each case's roll RMSE against the disturbance-free flight (deg)."""
    lines = ["roll RMSE against the disturbance-free flight (deg): " + ", ".join(_SUMMARY)]
    for case, flights in metrics.items():
        if case == "precision":
            continue
        cells = [f"{flights[c]['roll']['rmse_vs_disturbance_free_deg']:.3g}" for c in _SUMMARY if c in flights]
        lines.append(f"  {case:20s} " + "  ".join(cells))
    return "\n".join(lines)


def _reproduce(args: argparse.Namespace) -> int:
    from ..study import reproduce as study

    figures = not args.no_figures
    study.check_reproduce_arguments(
        args.out, seed=args.seed, n_points=args.n_points, figures=figures, names=("--out", "--seed", "--n-points")
    )
    at_bound = [0, 0]  # fits at a bound, fits

    def progress(message: str) -> None:
        # Quiet by default: a fit that ends at a bound is a finding about the data, not a
        # warning, and is said once at the end (every one with --verbose).
        if message.lstrip().startswith(("roll ", "pitch ", "yaw ")) and _AT_A_BOUND in message:
            at_bound[0] += 1
            if not args.verbose:
                return
        if "training 3 GPs" in message or "structure-aware training data and GPs" in message:
            at_bound[1] += 3
        study.main_progress(message)

    metrics = study.reproduce(args.out, seed=args.seed, n_points=args.n_points, figures=figures,
                              progress=progress, save_models=args.save_models)  # fmt: skip
    if args.verbose:
        print(study.write_metrics_markdown(metrics))
    else:
        print(_summary(metrics))
    if at_bound[0]:
        print(f"{at_bound[0]} of the {at_bound[1]} GP fits ended with a hyperparameter at its bound: expected, not an "
              "error (an input that does not explain the disturbance gets the longest length scale, i.e. it is "
              "ignored; nearly noise-free data the smallest noise variance); --verbose lists them")  # fmt: skip
    written = "metrics.json, metrics.md" + (", figures" if figures else "") + (", models/" if args.save_models else "")
    study.main_progress(f"written to {args.out}: {written}")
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
    p.add_argument("--verbose", action="store_true",
                   help="also print every GP fit that ended at a hyperparameter bound, and metrics.md whole")
    p.add_argument("--save-models", action="store_true",
                   help="also write each case's three trained GPs to DIR/models/<case>_{roll,pitch,yaw}.json "
                   "(what 'simulate --model' and 'export' read)")  # fmt: skip
    p.set_defaults(func=_reproduce)


#: Most seeds one study flies (``--seeds``).
MAX_SEEDS = 1000


def seeds_arg(text: str) -> list[int]:
    """Seeds as ``A-B`` (inclusive) or ``A,B,C``."""
    try:
        if "-" in text:
            lo, hi = (int(t) for t in text.split("-", 1))
            # A budget before anything is built: a study of more seeds than this is a
            # campaign (uamgpr campaign run), not a survey.
            if hi - lo + 1 > MAX_SEEDS:
                raise argparse.ArgumentTypeError(
                    f"names {hi - lo + 1} seeds, more than the {MAX_SEEDS} a study flies; "
                    "a larger sweep is a campaign (uamgpr campaign run)"
                )
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(t) for t in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be A-B or A,B,C (whole numbers), got {text!r}") from None
    if not seeds:
        raise argparse.ArgumentTypeError(f"names no seed: {text!r}")
    return [seed_arg(str(s)) for s in seeds]


def _study(args: argparse.Namespace) -> int:
    from ..study import reproduce, survey

    names = None if args.scenarios is None else [n.strip() for n in args.scenarios.split(",") if n.strip()]
    summary = survey.study(args.out, names=names, seeds=args.seeds, workers=args.workers,
                           figures=not args.no_figures, progress=reproduce.main_progress)  # fmt: skip
    reproduce.main_progress(
        f"written to {args.out}: README.md, table.md, survey.json, runs/" + (", figures/" if not args.no_figures else "")
    )
    print(survey.table_markdown(summary))
    return 0


def add_study(sub: Any) -> None:
    """The ``study`` command."""
    from ..study.survey import SURVEY_CONTROLLERS

    p = sub.add_parser(
        "study",
        help="the survey: every named scenario, every controller, seeds 0-9, sensors on",
        description="Fly every named scenario (or --scenarios) with every controller of the survey ("
        + ", ".join(SURVEY_CONTROLLERS) + ") at each seed, with the ADIS16470 sensors and a one-step delay "
        "unless a scenario has its own; write each job's result to DIR/runs as it finishes (a stopped study "
        "started again flies only what is missing), then README.md, table.md (median and worst over the seeds: "
        "RMSE against the disturbance-free flight, peak error, throttle-rate RMS, gap closed, losses), "
        "survey.json and a figure per scenario.",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed; resumed if it holds runs)")
    p.add_argument("--seeds", type=seeds_arg, default=list(range(10)), metavar="A-B|A,B", help="seeds (default 0-9)")
    p.add_argument("--scenarios", metavar="A,B", help="named scenarios, comma-separated (default: all)")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="jobs flown at once (default 1)")
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.set_defaults(func=_study)
