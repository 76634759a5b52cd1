"""The ``uamgpr`` command line.

Every usage or input error (a bad option, a path that cannot be written, a model file
that cannot be read) is one line on stderr, ``uamgpr: error: ...``, and exit status 2,
found before any training or flying; nothing is left behind. A failure while writing
after the work (disk full) is one line too, with status 1. Outputs are written
atomically with the user's umask (:mod:`uamgpr._io`).
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any, NoReturn

from ._io import check_output_file
from .errors import ParameterError, UamgprError
from .learn.controllers import CAMPAIGN_CONTROLLERS, CORE_CAPACITY, SIMULATE_CONTROLLERS, describe
from .learn.controllers import CONTROLLERS as ALL_CONTROLLERS
from .sim import scenarios
from .validation import SEED_MAX

__all__ = ["MAX_DURATION_S", "main"]

#: Longest flight ``uamgpr simulate --duration`` accepts (s). A flight keeps about 344
#: bytes per control step (600 s at 1 kHz: 206 MB); fly longer ones from Python.
MAX_DURATION_S = 600.0
#: Controllers ``uamgpr simulate`` can fly (the registry's, :mod:`uamgpr.learn.controllers`).
CONTROLLERS = SIMULATE_CONTROLLERS

_DESCRIPTION = (
    "GPR-compensated attitude autopilot for an octa-rotor air taxi, after Yoon, Lee & Tahk, "
    "CEAS EuroGNC 2022. 'reproduce' runs the paper's study (trains the GPs, flies cases 1 and 2 "
    "with four controllers, writes figures and metrics); 'simulate' flies one named scenario; "
    "'scenarios' lists the named scenarios; 'simulate' also flies a scenario file (.toml); 'campaign' runs "
    "Monte Carlo campaigns of dispersed flights."
)
_EPILOG = (
    "examples: uamgpr reproduce --out results | uamgpr simulate case1 --out c1.npz --plot c1.png "
    "--controller gpr | uamgpr scenarios"
)


class _UsageError(Exception):
    """A usage or input error found while parsing (argparse's ``error``)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{message} (see '{self.prog} --help')")


def _version() -> str:
    try:
        from importlib.metadata import PackageNotFoundError, version
    except ImportError:  # pragma: no cover
        return "unknown"
    try:
        return version("uamgpr")
    except PackageNotFoundError:
        return "unknown"


# ---------------------------------------------------------------------- argument types
# Each raises ArgumentTypeError; argparse prefixes "argument --name: ".


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def _duration(text: str) -> float:
    value = _finite_float(text)
    if not 0.0 < value <= MAX_DURATION_S:
        raise argparse.ArgumentTypeError(
            f"must be > 0 and at most {MAX_DURATION_S:g} s from the command line, got {text!r}"
        )
    return value


def _integer(text: str) -> int:
    try:
        return int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def _seed(text: str) -> int:
    """A seed of the study, 0 … :data:`uamgpr.validation.SEED_MAX`."""
    value = _integer(text)
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"must be an integer in 0 … {SEED_MAX}, got {text!r}")
    return value


def _n_points(text: str) -> int:
    value = _integer(text)
    if not 1 <= value <= CORE_CAPACITY:
        raise argparse.ArgumentTypeError(
            f"must be from 1 to {CORE_CAPACITY}, got {text!r}: the flight computer's GP holds at most "
            f"{CORE_CAPACITY} points per axis"
        )
    return value


# ---------------------------------------------------------------------- commands


def _check_plot(plot: str | None, out: Path) -> Path | None:
    if plot is None:
        return None
    from .study.plotting import figure_format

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


def _estimator(args: argparse.Namespace, scenario: Any) -> tuple[Any, str]:
    """The estimator ``--controller`` asks for and the words that say what flew."""
    from . import _core
    from .learn.gp import GaussianProcess

    if args.controller == "baseline":
        return None, "baseline (no compensation)"
    if args.controller == "observer":
        return _core.Estimator.observer(scenario.vehicle), "nonlinear disturbance observer (Chen 2004)"
    from .learn import training
    from .learn.controllers import gpr_estimator
    from .learn.features import DEFAULT_FEATURES
    from .study.reproduce import main_progress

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
    from .learn.data import paper_dataset

    seed = 0 if args.seed is None else args.seed
    main_progress(f"{scenario.name}: flying training data and training 3 GPs (seed {seed}, N = 50)")
    dataset = paper_dataset(scenario.disturbance, seed=seed, control_rate_hz=scenario.rate_hz)
    models3 = training.train_models(dataset, seed=seed, progress=main_progress)
    return gpr_estimator(models3, DEFAULT_FEATURES), f"GPR compensation (trained on this disturbance, seed {seed})"


def _simulate(args: argparse.Namespace) -> int:
    from .sim.flight import simulate

    # Everything is checked before anything is flown or trained.
    if Path(args.out).suffix.lower() != ".npz":
        raise ParameterError("--out", f"must end in .npz (the time histories are a numpy .npz file), got {args.out!r}")
    out = check_output_file(args.out, "--out")
    plot = _check_plot(args.plot, out)
    if args.model is not None and args.controller != "gpr":
        raise ParameterError("--model", "needs --controller gpr")
    if args.seed is not None and (args.controller != "gpr" or args.model is not None):
        raise ParameterError("--seed", "applies only to --controller gpr trained on the spot (without --model)")
    if args.scenario.lower().endswith(".toml"):
        from .sim.scenario import Scenario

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
        from .study.plotting import plot_attitude

        print(f"plot written to {plot_attitude(result, plot, label=flew)}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from .study import reproduce as study

    figures = not args.no_figures
    study.check_reproduce_arguments(
        args.out, seed=args.seed, n_points=args.n_points, figures=figures, names=("--out", "--seed", "--n-points")
    )
    metrics = study.reproduce(args.out, seed=args.seed, n_points=args.n_points, figures=figures, progress=study.main_progress)
    print(study.write_metrics_markdown(metrics))
    study.main_progress(f"written to {args.out}: metrics.json, metrics.md" + (", figures" if figures else ""))
    return 0


def _campaign_run(args: argparse.Namespace) -> int:
    import time

    from ._io import check_output_dir
    from .campaign import STORE_NAME, Campaign, Store

    start = time.perf_counter()
    campaign = Campaign.from_toml(args.spec, runs=args.runs)
    out = check_output_dir(args.out, [STORE_NAME, "plan.csv"], "--out")
    if args.scheduler is not None and args.workers is not None:
        raise ParameterError("--workers", "applies to the local pool; a --scheduler's cluster has its own workers")
    existing = out / STORE_NAME
    if existing.exists():
        # Refuse another campaign's directory before anything is drawn or flown.
        Store.open(out, campaign).close()
    if args.dry_run:
        from ._io import atomic_write

        plan = campaign.plan()
        text = plan.to_csv()

        def write(f: IO[bytes]) -> None:
            f.write(text.encode())

        atomic_write(out / "plan.csv", write)
        sys.stdout.write(text)
        bad = sum(1 for r in plan.rows if r[2] != "ok")
        print(f"dry run: {len(plan)} runs drawn, {bad} invalid, written to {out / 'plan.csv'}", file=sys.stderr)
        return 0
    executor = None
    workers = args.workers or 1
    client = None
    if args.scheduler is not None:
        try:
            Client = importlib.import_module("dask.distributed").Client
        except ImportError:
            raise ParameterError("--scheduler", "needs dask.distributed: pip install 'uamgpr[dask]'") from None
        try:
            client = Client(args.scheduler, timeout=30)
        except (OSError, TimeoutError) as e:
            raise ParameterError("--scheduler", f"{args.scheduler!r}: cannot connect: {e}") from None
        executor = client.get_executor()
        workers = max(1, len(client.scheduler_info().get("workers", {})))
    try:
        table = campaign.run(
            out, executor=executor, workers=workers, pool=args.pool, retry_failed=args.retry_failed,
            progress=None if not args.no_progress else False, log=lambda m: print(m, file=sys.stderr),
        )  # fmt: skip
    finally:
        if client is not None:
            client.close()
    runs = sorted(set(table.column("run_id")))
    failed = sorted({r[0] for r in table.rows if r[3] != "ok"})
    print(f"{campaign.name}: {len(runs)} runs stored in {out / STORE_NAME} ({len(failed)} failed) "
          f"in {time.perf_counter() - start:.1f} s")  # fmt: skip
    return 0


def _campaign_example(_: argparse.Namespace) -> int:
    from .campaign import EXAMPLE_SPEC

    sys.stdout.write(EXAMPLE_SPEC)
    return 0


def _campaign_table(args: argparse.Namespace) -> int:
    from .campaign import load_table, write_table

    if args.format == "parquet" and args.out is None:
        raise ParameterError("--format", "parquet needs --out FILE (Parquet is binary)")
    out = check_output_file(args.out, "--out") if args.out is not None else None
    if args.format == "parquet":
        try:
            importlib.import_module("pandas")
            importlib.import_module("pyarrow")
        except ImportError:
            raise ParameterError("--format", "parquet needs pandas and pyarrow: pip install 'uamgpr[parquet]'") from None
    table = load_table(args.dir)
    if out is None:
        sys.stdout.write(table.to_csv())
    else:
        print(f"{len(table)} rows written to {write_table(table, out, args.format)}", file=sys.stderr)
    return 0


def _campaign_replay(args: argparse.Namespace) -> int:
    from .campaign import Store

    if Path(args.out).suffix.lower() != ".npz":
        raise ParameterError("--out", f"must end in .npz (the time histories are a numpy .npz file), got {args.out!r}")
    out = check_output_file(args.out, "--out")
    plot = _check_plot(args.plot, out)
    store = Store.read(args.dir)
    try:
        campaign = store.campaign()
        record = store.record(args.run_id)
        if record is None:
            raise ParameterError("RUN_ID", f"{args.run_id} is not stored in {args.dir!r}")
        controller = args.controller or campaign.controllers[0]
        if controller not in campaign.controllers:
            raise ParameterError("--controller", f"must be one of this campaign's {', '.join(campaign.controllers)}, got {controller!r}")
        recorded = record.results.get(controller, {})
        models = store.load_models()
    finally:
        store.close()
    result, metrics = campaign.replay(record, controller, models)
    path = result.save(out)
    print(f"run {record.run_id} (seed {record.seed}) flown again with {controller}: {len(result.t)} steps, written to {path}")
    if plot is not None:
        from .study.plotting import plot_attitude

        print(f"plot written to {plot_attitude(result, plot, label=f'{controller}, run {record.run_id}')}")
    if "metrics" not in recorded:
        print(f"the campaign recorded this run as failed: {recorded.get('error', '')}")
        return 0
    if metrics != recorded["metrics"]:
        diff = [f"{a}.{k}" for a in metrics for k in metrics[a] if recorded["metrics"].get(a, {}).get(k) != metrics[a][k]]
        print(f"uamgpr: error: the replayed metrics differ from the record: {', '.join(diff) or 'keys differ'}", file=sys.stderr)
        return 1
    print("metrics identical to the campaign's record")
    return 0


def _campaign_report(args: argparse.Namespace) -> int:
    from .campaign import Store
    from .campaign.report import write_report

    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise ParameterError("report", "figures need matplotlib: pip install 'uamgpr[plot]'") from None
    store = Store.read(args.dir)
    try:
        campaign = store.campaign()
        table = store.table(campaign)
    finally:
        store.close()
    out = Path(args.out) if args.out is not None else Path(args.dir) / "report"
    path = write_report(table, campaign, out)
    sys.stdout.write(path.read_text(encoding="utf-8"))
    print(f"report written to {path} (figures beside it)", file=sys.stderr)
    return 0


def _nonnegative(text: str) -> int:
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def _positive(text: str) -> int:
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}")
    return value


def _add_campaign(sub: Any) -> None:
    p = sub.add_parser(
        "campaign", help="Monte Carlo campaigns: dispersed runs, resumable, on this machine or a Dask cluster",
        description="Monte Carlo campaigns (uamgpr.campaign): 'run' flies a specification's dispersed runs into a "
        "store, resuming where it stopped; 'example' prints a specification; 'table', 'replay' and 'report' read "
        "a campaign's store.",
    )  # fmt: skip
    csub = p.add_subparsers(dest="campaign_command", required=True, metavar="{run,example,table,replay,report}")
    r = csub.add_parser("run", help="fly the runs not yet stored in --out",
                        description="Fly a campaign's runs into DIR/campaign.sqlite, one transaction per run; run "
                        "again with the same --out to resume (after kill -9 too). A directory holding another "
                        "campaign is refused.")  # fmt: skip
    r.add_argument("spec", metavar="SPEC.toml", help="the campaign specification ('uamgpr campaign example')")
    r.add_argument("--out", required=True, metavar="DIR", help="the campaign's directory (created if needed)")
    r.add_argument("--workers", type=_positive, help="local pool size (default 1)")
    r.add_argument("--pool", choices=("threads", "processes"), default="threads",
                   help="local pool of threads (default: the core releases the interpreter) or processes")  # fmt: skip
    r.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://host:8786, instead of the local pool")
    r.add_argument("--dry-run", action="store_true", help="draw the run table, write DIR/plan.csv and print it; fly nothing")
    r.add_argument("--runs", type=_positive, help="override the specification's number of runs")
    r.add_argument("--retry-failed", action="store_true", help="fly the runs recorded as failed again")
    r.add_argument("--no-progress", action="store_true", help="no progress bar (there is none when stderr is not a terminal)")
    r.set_defaults(func=_campaign_run)
    e = csub.add_parser("example", help="print a commented example specification that runs as it is")
    e.set_defaults(func=_campaign_example)
    t = csub.add_parser("table", help="the per-run table (one row per run and controller)")
    t.add_argument("dir", metavar="DIR")
    t.add_argument("--format", choices=("csv", "parquet"), default="csv")
    t.add_argument("--out", metavar="FILE", help="write to FILE instead of stdout")
    t.set_defaults(func=_campaign_table)
    rp = csub.add_parser("replay", help="fly one run again from its record, with its full history and a figure")
    rp.add_argument("dir", metavar="DIR")
    rp.add_argument("run_id", type=_nonnegative, metavar="RUN_ID")
    rp.add_argument("--out", required=True, metavar="FILE.npz")
    rp.add_argument("--plot", metavar="FILE", help="also write a figure of attitude against command")
    rp.add_argument("--controller", metavar="NAME",
                    help="which of the campaign's controllers (default: the first); campaigns fly "
                    + ", ".join(CAMPAIGN_CONTROLLERS))  # fmt: skip
    rp.set_defaults(func=_campaign_replay)
    rep = csub.add_parser("report", help="statistics, paired comparison, worst runs and figures (Markdown + PNG)")
    rep.add_argument("dir", metavar="DIR")
    rep.add_argument("--out", metavar="REPORT_DIR", help="where to write report.md and the figures (default DIR/report)")
    rep.set_defaults(func=_campaign_report)


def _list(_: argparse.Namespace) -> int:
    for name in scenarios.names():
        print(f"{name:24s} {scenarios.get(name).description}")
    return 0


def _parser() -> _Parser:
    parser = _Parser(prog="uamgpr", description=_DESCRIPTION, epilog=_EPILOG)
    parser.add_argument("--version", action="version", version=f"uamgpr {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{reproduce,simulate,scenarios,campaign}")

    p = sub.add_parser(
        "reproduce",
        help="the paper's study: train the GPs, fly both cases, write figures and metrics",
        description="The paper's study (section 4) and beyond: fly the training data, train one GP per axis "
        "and case, fly case 1, case 2 (±30 % inertia) and disturbance_change (case 1, then a jump to a "
        "disturbance never trained on) with every controller: " + describe(ALL_CONTROLLERS) + "; "
        "and write metrics.json, metrics.md and the figures (Fig. 5(a), 5(b), 6, and the same for the new "
        "case) into the directory --out.",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    p.add_argument("--seed", type=_seed, default=0, help="seed of the training flights, sampling and restarts (default 0)")
    p.add_argument("--n-points", type=_n_points, default=50, metavar="N", help=f"GP training points per axis, 1 to {CORE_CAPACITY} (default 50, the paper's N)")
    p.add_argument("--no-figures", action="store_true", help="metrics only")
    p.set_defaults(func=_reproduce)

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
    p.add_argument("--controller", choices=CONTROLLERS, default="baseline",
                   help="what compensates the disturbance (default baseline): " + describe(CONTROLLERS)
                        + "; gpr flies --model files, or models trained on the spot")  # fmt: skip
    p.add_argument("--model", nargs=3, metavar=("ROLL.json", "PITCH.json", "YAW.json"),
                   help="with --controller gpr: the three GP model files (GaussianProcess.save) to fly")  # fmt: skip
    p.add_argument("--seed", type=_seed, help="with --controller gpr and no --model: seed of the training (default 0)")
    p.add_argument("--duration", type=_duration, help=f"override the duration (s, at most {MAX_DURATION_S:g})")
    p.add_argument("--allocation", choices=("saturation_aware", "pseudo_inverse"), help="control allocation")
    p.set_defaults(func=_simulate)

    p = sub.add_parser(
        "scenarios", aliases=["list"], help="list the named scenarios, one line each",
        description="List the named scenarios, one line each (the paper's cases and the real flight conditions).",
    )  # fmt: skip
    p.set_defaults(func=_list)
    _add_campaign(sub)

    # ---- export (issue 12): a self-contained block.
    p = sub.add_parser(
        "export", help="write three trained GP model files as a C header and a Rust const module",
        description="Write the compensator of three GP model files (p, q, r axes; GaussianProcess.save, format "
        "version 3) as uamgpr_model.h (static const arrays and a UamgprConfig, or UamgprConfigF32 with "
        "--dtype f32, for the C ABI, crates/uam-ffi) and uamgpr_model.rs (const ModelParts for a no_std crate), "
        "with the data's SHA-256. The features, vehicle and gains come from the files, which must agree.",
    )  # fmt: skip
    p.add_argument("models", nargs=3, metavar="MODEL", help="the p, q and r model files, in that order")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if needed)")
    p.add_argument("--dtype", choices=("f64", "f32"), default="f64",
                   help="scalar type of the exported data: double (f64, UamgprConfig) or float (f32, UamgprConfigF32)")  # fmt: skip
    p.set_defaults(func=_export)
    p = sub.add_parser(
        "upgrade-model", help="re-save a model file of format version 1 or 2 as version 3",
        description="Re-save a GP model file of an earlier release (format version 1 or 2, which record no "
        "feature names, vehicle or gains) as format version 3, recording them: the features, one per model "
        "input, and the vehicle and gains of --scenario (default: the paper's vehicle and gains, which "
        "uamgpr reproduce and simulate --controller gpr train with). Written atomically.",
    )  # fmt: skip
    p.add_argument("model", metavar="OLD", help="the model file to upgrade")
    p.add_argument("--out", required=True, metavar="NEW", help="the version-3 file to write (may be OLD itself)")
    p.add_argument("--features", nargs="+", required=True, metavar="NAME",
                   help="the model's input features, in order (the paper's: u v w phi theta psi command)")  # fmt: skip
    p.add_argument("--scenario", metavar="NAME_OR_TOML",
                   help="the scenario whose vehicle and gains the training data were flown with")  # fmt: skip
    p.add_argument("--axis", choices=("roll", "pitch", "yaw"),
                   help="the rate axis (p, q, r) whose disturbance the model estimates; export then checks the order")  # fmt: skip
    p.set_defaults(func=_upgrade_model)
    # ---- end of export.
    return parser


def _export(args: argparse.Namespace) -> int:
    from .firmware.export import export_compensator

    dtype = {"f64": "float64", "f32": "float32"}[args.dtype]
    header, rust = export_compensator(args.models, args.out, dtype=dtype)
    print(f"wrote {header} and {rust}")
    return 0


def _upgrade_model(args: argparse.Namespace) -> int:
    from .learn.gp import GaussianProcess
    from .learn.model_file import TrainingContext
    from .sim.scenario import Scenario

    if args.scenario is None:
        scenario = Scenario()
    elif args.scenario.lower().endswith(".toml"):
        scenario = Scenario.from_toml(args.scenario)
    else:
        scenario = scenarios.get(args.scenario)
    context = TrainingContext(tuple(args.features), scenario.vehicle, scenario.gains, args.axis)
    out = check_output_file(args.out, "--out")
    GaussianProcess.upgrade_file(args.model, out, context=context)
    print(f"wrote {out} (model file version 3: features {' '.join(args.features)})")
    return 0


def _fail(message: str, code: int) -> int:
    print(f"uamgpr: error: {' '.join(str(message).splitlines())}", file=sys.stderr)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``uamgpr`` command; returns the exit status (``--help`` and
    ``--version`` exit through ``SystemExit(0)``)."""
    try:
        args = _parser().parse_args(argv)
        code: int = args.func(args)
    except (_UsageError, UamgprError) as err:
        return _fail(str(err), 2)
    except OSError as err:
        where = f" {err.filename!r}" if err.filename else ""
        return _fail(f"cannot write or read{where}: {err.strerror or err}", 1)
    except KeyboardInterrupt:
        return _fail("interrupted", 130)
    return code


if __name__ == "__main__":
    sys.exit(main())
