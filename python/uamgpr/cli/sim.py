"""``uamgpr simulate`` and ``uamgpr scenarios``: fly one scenario, list the named ones."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..learn.controllers import SIMULATE_CONTROLLERS, describe
from ..sim import scenarios
from ._args import MAX_DURATION_S, check_output_file, check_plot, duration_arg, seed_arg

__all__ = ["CONTROLLERS", "add"]

#: Controllers ``uamgpr simulate`` can fly (the registry's, :mod:`uamgpr.learn.controllers`).
CONTROLLERS = SIMULATE_CONTROLLERS


def _estimator(args: argparse.Namespace, scenario: Any) -> tuple[Any, str]:
    """The estimator ``--controller`` asks for and the words that say what flew."""
    from .. import _core
    from ..learn.gp import GaussianProcess

    if args.controller == "baseline":
        return None, "baseline (no compensation)"
    if args.controller == "observer":
        return _core.Estimator.observer(scenario.vehicle), "nonlinear disturbance observer (Chen 2004)"
    if args.controller in ("indi", "truth"):
        from ..learn.controllers import INDI_CUTOFF_HZ, controller_flight

        words = {
            "indi": f"INDI (its {INDI_CUTOFF_HZ:g} Hz Butterworth estimate, the rotor lag modelled)",
            "truth": "truth (the plant's true lumped disturbance as the estimate: the floor)",
        }
        return controller_flight(args.controller, scenario)[1], words[args.controller]
    from ..learn import training
    from ..learn.controllers import gpr_estimator
    from ..learn.features import DEFAULT_FEATURES
    from ..study.reproduce import main_progress

    if args.model is not None:
        models = []
        for axis, path in zip(("roll", "pitch", "yaw"), args.model):
            gp = GaussianProcess.load(path)
            features = gp.context_.features if gp.context_ is not None else ()
            if features != DEFAULT_FEATURES:
                raise ParameterError(
                    "--model", f"{path!r} ({axis}): its inputs are {', '.join(features)}; simulate flies models of "
                    f"the {len(DEFAULT_FEATURES)} default features ({', '.join(DEFAULT_FEATURES)})"
                )
            models.append(gp)
        try:
            estimator = gpr_estimator(models, DEFAULT_FEATURES)
        except ParameterError as e:
            raise ParameterError(f"--model: {e.field}", e.problem) from None
        names = ", ".join(Path(p).name for p in args.model)
        return estimator, f"GPR compensation (models {names})"
    from ..learn.data import paper_dataset

    seed = 0 if args.seed is None else args.seed
    main_progress(f"{scenario.name}: flying training data and training 3 GPs (seed {seed}, N = 50)")
    dataset = paper_dataset(scenario.disturbance, seed=seed, control_rate_hz=scenario.rate_hz)
    models3 = training.train_models(dataset, seed=seed, progress=main_progress)
    return gpr_estimator(models3, DEFAULT_FEATURES), f"GPR compensation (trained on this disturbance, seed {seed})"


def _simulate(args: argparse.Namespace) -> int:
    from ..sim.flight import simulate

    # Everything is checked before anything is flown or trained.
    if Path(args.out).suffix.lower() != ".npz":
        raise ParameterError("--out", f"must end in .npz (the time histories are a numpy .npz file), got {args.out!r}")
    out = check_output_file(args.out, "--out")
    plot = check_plot(args.plot, out)
    report = None
    if args.html is not None:
        if Path(args.html).suffix.lower() not in (".html", ".htm"):
            raise ParameterError("--html", f"must end in .html (a self-contained HTML report), got {args.html!r}")
        report = check_output_file(args.html, "--html")
    ulog = None
    if args.ulog is not None:
        if Path(args.ulog).suffix.lower() != ".ulg":
            raise ParameterError("--ulog", f"must end in .ulg (a PX4 ULog file), got {args.ulog!r}")
        ulog = check_output_file(args.ulog, "--ulog")
        if ulog.resolve() == out.resolve():
            raise ParameterError("--ulog", "is the --out file")
    if args.model is not None and args.controller != "gpr":
        raise ParameterError("--model", "needs --controller gpr")
    if args.seed is not None and (args.controller != "gpr" or args.model is not None):
        raise ParameterError("--seed", "applies only to --controller gpr trained on the spot (without --model)")
    if args.scenario.lower().endswith(".toml"):
        from ..sim.scenario import Scenario

        scenario = Scenario.from_toml(args.scenario)
    else:
        scenario = scenarios.get(args.scenario)
    if args.duration is not None:
        if args.duration < 1.0 / scenario.rate_hz:
            raise ParameterError(
                "--duration", f"must be at least one control step ({1.0 / scenario.rate_hz:g} s), got {args.duration:g}"
            )
        scenario = scenario.with_(duration=args.duration)
    if args.allocation is not None:
        scenario = scenario.with_(allocation=args.allocation)
    estimator, flew = _estimator(args, scenario)

    result = simulate(scenario, estimator)
    path = result.save(out)
    print(f"{scenario.name}: {len(result.t)} steps flown with {flew}, written to {path}")
    if plot is not None:
        from ..study.plotting import plot_attitude

        print(f"plot written to {plot_attitude(result, plot, label=flew)}")
    if ulog is not None:
        print(f"ULog written to {result.save_ulog(ulog)} (Flight Review, PlotJuggler, pyulog)")
    if report is not None:
        from ..sim.report_html import save_flight_report

        nominal = simulate(scenario.disturbance_free())
        print(f"HTML report written to {save_flight_report(result, report, nominal)} (open it in a browser; it needs no network)")
    return 0


def _list(_: argparse.Namespace) -> int:
    for name in scenarios.names():
        print(f"{name:24s} {scenarios.get(name).description}")
    return 0


def add(sub: Any) -> None:
    """The ``simulate`` and ``scenarios`` commands."""
    p = sub.add_parser(
        "simulate",
        help="fly a named scenario and save its time histories",
        description="Fly one named scenario ('uamgpr scenarios') or a scenario file with the chosen controller and save its time "
        "histories as .npz (and a figure of the attitude).",
    )
    p.add_argument("scenario", metavar="SCENARIO",
                   help="a scenario file (FILE.toml, see Scenario.to_toml) or one of: " + ", ".join(scenarios.names()))  # fmt: skip
    p.add_argument("--out", required=True, metavar="FILE.npz", help="output .npz file")
    p.add_argument("--plot", metavar="FILE", help="also write a figure of attitude against command (.png, .pdf or .svg)")
    p.add_argument("--html", metavar="FILE.html",
                   help="also write a self-contained HTML report (attitude, rates, throttles, estimate, wind, gyro "
                   "spectrum; zoom and hover; needs bokeh: the [html] extra)")
    p.add_argument("--ulog", metavar="FILE.ulg",
                   help="also write the flight as a PX4 ULog file (PX4's topic names: Flight Review, PlotJuggler)")
    p.add_argument("--controller", choices=CONTROLLERS, default="baseline",
                   help="what compensates the disturbance (default baseline): " + describe(CONTROLLERS)
                        + "; gpr flies --model files, or models trained on the spot")  # fmt: skip
    p.add_argument("--model", nargs=3, metavar=("ROLL.json", "PITCH.json", "YAW.json"),
                   help="with --controller gpr: the three GP model files (GaussianProcess.save) to fly")  # fmt: skip
    p.add_argument("--seed", type=seed_arg, help="with --controller gpr and no --model: seed of the training (default 0)")
    p.add_argument("--duration", type=duration_arg, help=f"override the duration (s, at most {MAX_DURATION_S:g})")
    p.add_argument("--allocation", choices=("saturation_aware", "pseudo_inverse"), help="control allocation")
    p.set_defaults(func=_simulate)

    p = sub.add_parser(
        "scenarios", aliases=["list"], help="list the named scenarios, one line each",
        description="List the named scenarios, one line each (the paper's cases and the real flight conditions).",
    )  # fmt: skip
    p.set_defaults(func=_list)
