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


#: How long ``--scheduler`` waits for the Dask scheduler to answer (s).
SCHEDULER_TIMEOUT_S = 10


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
            client = Client(args.scheduler, timeout=SCHEDULER_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as e:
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


#: What DIR is, for the commands that read a campaign.
_STORE_DIR = "a campaign's directory (the --out of 'uamgpr campaign run')"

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
        # The bar first: tqdm's import and its locks and monitor thread are set up before
        # anything is written, so that Ctrl-C while the plan is drawn meets plain loops.
        tqdm = importlib.import_module("tqdm").tqdm  # untyped, as the campaign's own bar
        bar = tqdm(total=campaign.runs, unit="run", desc="dry run", file=sys.stderr, disable=not sys.stderr.isatty(),
                   leave=False)  # fmt: skip
        text = io.TextIOWrapper(f, encoding="utf-8", newline="", write_through=True)
        writers = [csv.writer(t, lineterminator="\n") for t in (text, echo) if t is not None]
        for w in writers:
            w.writerow(campaign.plan_columns())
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
    from ..campaign.run import replay_run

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
        controller = campaign.controllers[0] if args.controller is None else args.controller
        if controller not in campaign.controllers:
            raise ParameterError("--controller", f"must be one of this campaign's {', '.join(campaign.controllers)}, got {controller!r}")
        models = store.load_models()
        structure = store.load_models(STRUCTURE)
    finally:
        store.close()
    replay = replay_run(campaign, record, controller, models, structure)
    result = replay.result
    path = result.save(out)
    print(f"run {record.run_id} (seed {record.seed}) flown again with {controller}: {len(result.t)} steps, written to {path}")
    if plot is not None:
        from ..study.plotting import plot_attitude

        print(f"plot written to {plot_attitude(result, plot, label=f'{controller}, run {record.run_id}')}")
    if replay.recorded is None:
        print(f"the campaign recorded this run as failed: {record.results.get(controller, {}).get('error', '')}")
        return 0
    diff = replay.differences()
    if diff:
        print(f"uamgpr: error: the replayed metrics differ from the record: {', '.join(diff)}", file=sys.stderr)
        return 1
    print("metrics identical to the campaign's record")
    return 0


def _campaign_report(args: argparse.Namespace) -> int:
    from ..campaign import Store
    from ..campaign.report import write_report

    if args.html is not None:
        return _campaign_report_html(args)
    for given, name in ((args.worst is not None, "--worst"), (bool(args.replay), "--replay")):
        if given:
            raise ParameterError(name, "applies to the HTML report: add --html")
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


def _campaign_report_html(args: argparse.Namespace) -> int:
    """``campaign report DIR --html [FILE.html]``: the page and the flight reports of the
    worst and named runs (:mod:`uamgpr.campaign.report_html`), every input and output
    checked before anything is flown or written."""
    from .._io import check_output_dir

    if args.out is not None:
        raise ParameterError("--out", "is the Markdown report's directory; the HTML report goes to --html FILE.html")
    try:
        importlib.import_module("bokeh")
    except ImportError:
        raise ParameterError("--html", "needs bokeh: pip install 'uamgpr[html]'") from None
    from ..campaign.report_html import HTML_NAME, RUNS_DIR, read_campaign, write_html_report

    read_campaign(args.dir)  # a missing, empty or corrupt store is named before any output is checked
    path = Path(args.html) if args.html else Path(args.dir) / HTML_NAME
    if path.suffix.lower() not in (".html", ".htm"):
        raise ParameterError("--html", f"must end in .html (a self-contained HTML page), got {args.html!r}")
    check_output_file(path, "--html")
    check_output_dir(path.parent / RUNS_DIR, [], "--html")
    worst = 10 if args.worst is None else args.worst
    report = write_html_report(args.dir, path, worst=worst, replay=args.replay, log=lambda m: print(m, file=sys.stderr))
    print(f"HTML report written to {report.path} with {len(report.flights)} flight reports in "
          f"{report.path.parent / RUNS_DIR} (open it in a browser; it needs no network)", file=sys.stderr)  # fmt: skip
    if report.differing:
        runs = ", ".join(f"run {f.run_id} with {f.controller} ({', '.join(f.differences)})" for f in report.differing)
        print(f"uamgpr: error: the replayed metrics differ from the record: {runs}", file=sys.stderr)
        return 1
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
    t.add_argument("dir", metavar="DIR", help=_STORE_DIR)
    t.add_argument("--format", choices=("csv", "parquet"), default="csv",
                   help="CSV (default) or Parquet (needs pandas and pyarrow: the [parquet] extra, and --out)")  # fmt: skip
    t.add_argument("--out", metavar="FILE", help="write to FILE instead of stdout")
    t.set_defaults(func=_campaign_table)
    rp = csub.add_parser("replay", help="fly one run again from its record, with its full history and a figure")
    rp.add_argument("dir", metavar="DIR", help=_STORE_DIR)
    rp.add_argument("run_id", type=nonnegative_arg, metavar="RUN_ID",
                    help="the run to fly again (the run_id column of 'uamgpr campaign table')")
    rp.add_argument("--out", required=True, metavar="FILE.npz",
                    help="where to write the flight's time histories (numpy .npz, SimulationResult.load)")
    rp.add_argument("--plot", metavar="FILE", help="also write a figure of attitude against command")
    rp.add_argument("--controller", metavar="NAME",
                    help="which of the campaign's controllers (default: the first); campaigns fly "
                    + ", ".join(CAMPAIGN_CONTROLLERS))  # fmt: skip
    rp.set_defaults(func=_campaign_replay)
    rep = csub.add_parser("report", help="statistics, paired comparison, worst runs and figures (Markdown + PNG, or HTML)",
                          description="The campaign's report: Markdown and PNG figures into --out, or with --html one "
                          "self-contained HTML page (zoom, hover, a click through to the flight reports of the worst "
                          "runs, flown again).")  # fmt: skip
    rep.add_argument("dir", metavar="DIR", help=_STORE_DIR)
    rep.add_argument("--out", metavar="REPORT_DIR", help="where to write report.md and the figures (default DIR/report)")
    rep.add_argument("--html", nargs="?", const="", metavar="FILE.html",
                     help="write the HTML report instead (default DIR/report.html), the flight reports in runs/ beside it; "
                     "needs bokeh: the [html] extra")  # fmt: skip
    rep.add_argument("--worst", type=nonnegative_arg, metavar="K",
                     help="with --html: replay the K worst runs of each controller into flight reports (default 10)")
    rep.add_argument("--replay", type=nonnegative_arg, action="append", default=[], metavar="RUN_ID",
                     help="with --html: also replay this run with every controller (repeat for more runs)")
    rep.set_defaults(func=_campaign_report)

