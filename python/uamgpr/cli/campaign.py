"""``uamgpr campaign run|example|table|replay|report``: Monte Carlo campaigns."""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path
from typing import IO, Any

from ..errors import ParameterError
from ..learn.controllers import CAMPAIGN_CONTROLLERS
from ._args import check_output_file, check_plot, nonnegative_arg, positive_arg

__all__ = ["add"]


def _campaign_run(args: argparse.Namespace) -> int:
    import time

    from .._io import check_output_dir
    from ..campaign import STORE_NAME, Campaign, Store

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
        return _dry_run(campaign, out)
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
    from ..campaign import EXAMPLE_SPEC

    sys.stdout.write(EXAMPLE_SPEC)
    return 0


def _campaign_table(args: argparse.Namespace) -> int:
    from ..campaign import load_table, write_table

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


#: A dry run prints its plan on stdout up to this many runs (it is always in plan.csv).
DRY_RUN_ECHO = 1000


def _dry_run(campaign: Any, out: Path) -> int:
    """Draw the plan into ``out/plan.csv`` as it is drawn (atomically: a stopped dry run
    leaves no plan), with a progress bar on a terminal; echo it when it is short."""
    import csv
    import io

    from .._io import atomic_write
    from ..campaign.table import csv_cells

    counts = {"runs": 0, "invalid": 0}
    echo = io.StringIO() if campaign.runs <= DRY_RUN_ECHO else None

    def write(f: IO[bytes]) -> None:
        text = io.TextIOWrapper(f, encoding="utf-8", newline="", write_through=True)
        writers = [csv.writer(t, lineterminator="\n") for t in (text, echo) if t is not None]
        for w in writers:
            w.writerow(campaign.plan_columns())
        tqdm = importlib.import_module("tqdm").tqdm  # untyped, as the campaign's own bar
        bar = tqdm(total=campaign.runs, unit="run", desc="dry run", file=sys.stderr, disable=not sys.stderr.isatty(),
                   leave=False)  # fmt: skip
        for row in campaign.plan_rows():
            for w in writers:
                w.writerow(csv_cells(row))
            counts["runs"] += 1
            counts["invalid"] += row[2] != "ok"
            bar.update()
        bar.close()
        text.flush()
        text.detach()

    path = atomic_write(out / "plan.csv", write)
    if echo is not None:
        sys.stdout.write(echo.getvalue())
    print(f"dry run: {counts['runs']} runs drawn, {counts['invalid']} invalid, written to {path}", file=sys.stderr)
    return 0


def _campaign_replay(args: argparse.Namespace) -> int:
    from ..campaign import Store
    from ..campaign.campaign import STRUCTURE

    if Path(args.out).suffix.lower() != ".npz":
        raise ParameterError("--out", f"must end in .npz (the time histories are a numpy .npz file), got {args.out!r}")
    out = check_output_file(args.out, "--out")
    plot = check_plot(args.plot, out)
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
        structure = store.load_models(STRUCTURE)
    finally:
        store.close()
    result, metrics = campaign.replay(record, controller, models, structure)
    path = result.save(out)
    print(f"run {record.run_id} (seed {record.seed}) flown again with {controller}: {len(result.t)} steps, written to {path}")
    if plot is not None:
        from ..study.plotting import plot_attitude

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
    from ..campaign import Store
    from ..campaign.report import write_report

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


def add(sub: Any) -> None:
    """The ``campaign`` command and its subcommands."""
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
    r.add_argument("--workers", type=positive_arg, help="local pool size (default 1)")
    r.add_argument("--pool", choices=("threads", "processes"), default="threads",
                   help="local pool of threads (default: the core releases the interpreter) or processes")  # fmt: skip
    r.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, e.g. tcp://host:8786, instead of the local pool")
    r.add_argument("--dry-run", action="store_true", help="draw the run table, write DIR/plan.csv and print it; fly nothing")
    r.add_argument("--runs", type=positive_arg, help="override the specification's number of runs")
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
    rp.add_argument("run_id", type=nonnegative_arg, metavar="RUN_ID")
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

