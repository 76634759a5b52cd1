"""The report of a Monte Carlo campaign (``uamgpr campaign report DIR``): statistics per
controller and metric, a paired comparison on the same dispersed runs, the worst runs
with their dispersed values, and figures (empirical CDFs of each metric per controller,
the report metric against each dispersed value). Markdown and PNG, written atomically.

Statistics are over the runs a controller flew (failed runs are counted, not averaged);
percentiles are numpy's linear interpolation. Paired comparison of controllers A and B
on one metric (lower is better), over the runs both flew: *win rate* the fraction of
runs where A's value is below B's (ties count one half); *median ratio* and *p95
ratio* of A/B, each value first raised to :data:`RATIO_FLOOR_DEG`: below it an error
is numerical noise (a steady error of 1e-10 deg against one of 1e-12 is no 100× win),
and two values at the floor have the ratio 1.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from itertools import combinations
from pathlib import Path
from typing import IO, Any

import numpy as np

from .._io import atomic_write
from ..sim.metrics import AXES
from .campaign import Campaign
from .table import METRICS, CampaignTable

__all__ = ["RATIO_FLOOR_DEG", "REPORT_NAME", "paired", "statistics", "worst_runs", "write_report"]

REPORT_NAME = "report.md"
#: Metrics of the paired comparison (each axis).
PAIRED_METRICS = ("steady_state_error_deg", "peak_error_deg", "rmse_vs_command_deg", "rmse_vs_disturbance_free_deg")
#: The floor of the paired ratios (deg; every paired metric is an angle): 0.001 deg, an
#: eighth of the smallest error the study resolves (case 1's roll RMSE against the
#: disturbance-free flight with the GPR and no sensor noise, 0.008 deg).
RATIO_FLOOR_DEG = 1e-3


def _values(table: CampaignTable, controller: str, column: str) -> dict[int, float]:
    """run id → value of ``column`` for ``controller``'s flown runs."""
    ci, ri, ki = table.columns.index("controller"), table.columns.index("run_id"), table.columns.index(column)
    return {r[ri]: r[ki] for r in table.rows if r[ci] == controller and r[ki] is not None}


def statistics(table: CampaignTable, campaign: Campaign) -> dict[str, dict[str, dict[str, float]]]:
    """controller → metric column → {n, failed, mean, std, p50, p95, p99, max}."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    ci, si = table.columns.index("controller"), table.columns.index("status")
    for c in campaign.controllers:
        failed = sum(1 for r in table.rows if r[ci] == c and r[si] != "ok")
        per: dict[str, dict[str, float]] = {}
        for col in _metric_columns(table):
            v = np.array(list(_values(table, c, col).values()), dtype=np.float64)
            if len(v) == 0:
                continue
            p50, p95, p99 = np.percentile(v, [50, 95, 99])
            per[col] = {"n": float(len(v)), "failed": float(failed), "mean": float(v.mean()), "std": float(v.std(ddof=1)) if len(v) > 1 else 0.0,
                        "p50": float(p50), "p95": float(p95), "p99": float(p99), "max": float(v.max())}  # fmt: skip
        out[c] = per
    return out


def _metric_columns(table: CampaignTable) -> list[str]:
    return [f"{a}.{m}" for a in AXES for m in METRICS if f"{a}.{m}" in table.columns]


def paired(table: CampaignTable, campaign: Campaign) -> list[dict[str, Any]]:
    """For each pair of controllers and each paired metric and axis: n, win rate of the
    first, median and p95 of the ratio first/second (module docs)."""
    rows = []
    for a, b in combinations(campaign.controllers, 2):
        for m in PAIRED_METRICS:
            for axis in AXES:
                col = f"{axis}.{m}"
                if col not in table.columns:
                    continue
                va, vb = _values(table, a, col), _values(table, b, col)
                common = sorted(set(va) & set(vb))
                if not common:
                    continue
                x = np.array([va[k] for k in common])
                y = np.array([vb[k] for k in common])
                win = float(np.mean((x < y) + 0.5 * (x == y)))
                ratio = np.maximum(x, RATIO_FLOOR_DEG) / np.maximum(y, RATIO_FLOOR_DEG)
                med, p95 = np.percentile(ratio, [50, 95])
                rows.append({"a": a, "b": b, "metric": col, "n": len(common), "win_rate": win,
                             "median_ratio": float(med), "p95_ratio": float(p95)})  # fmt: skip
    return rows


def worst_runs(table: CampaignTable, campaign: Campaign, controller: str, k: int = 10) -> list[tuple[Any, ...]]:
    """The ``k`` runs where ``controller``'s report metric is largest, failed runs first
    (rows of the table)."""
    ci, si = table.columns.index("controller"), table.columns.index("status")
    mi = table.columns.index(campaign.report_metric)
    mine = [r for r in table.rows if r[ci] == controller]
    failed = [r for r in mine if r[si] != "ok"]
    flown = sorted((r for r in mine if r[si] == "ok" and r[mi] is not None), key=lambda r: -r[mi])
    return (failed + flown)[:k]


def _fmt(v: Any) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _save_figure(fig: Any, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)

    def write(f: IO[bytes]) -> None:
        f.write(buf.getvalue())

    atomic_write(path, write)


def _figures(table: CampaignTable, campaign: Campaign, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    for m in METRICS:
        cols = [f"{a}.{m}" for a in AXES]
        if not any(_values(table, c, col) for c in campaign.controllers for col in cols):
            continue
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), constrained_layout=True)
        for ax, axis, col in zip(axes, AXES, cols):
            for c in campaign.controllers:
                v = np.sort(np.array(list(_values(table, c, col).values())))
                if len(v):
                    ax.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=c)
            ax.set_title(f"{axis}")
            ax.set_xlabel(m)
            ax.set_ylabel("fraction of runs ≤ x")
            ax.grid(alpha=0.3)
        axes[0].legend()
        fig.suptitle(f"{campaign.name}: empirical CDF of {m}")
        name = f"ecdf_{m}.png"
        _save_figure(fig, out / name)
        plt.close(fig)
        names.append(name)
    if campaign.dispersions:
        n = len(campaign.dispersions)
        ncol = min(3, n)
        nrow = math.ceil(n / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.4 * nrow), constrained_layout=True, squeeze=False)
        ri = table.columns.index("run_id")
        for ax, d in zip(axes.flat, campaign.dispersions):
            pi = table.columns.index(d.path)
            values = {r[ri]: r[pi] for r in table.rows}
            categorical = any(isinstance(v, str) for v in values.values())
            cats = sorted({v for v in values.values() if v is not None}, key=str) if categorical else []
            for c in campaign.controllers:
                metric = _values(table, c, campaign.report_metric)
                ks = sorted(metric)
                xs = [cats.index(values[k]) if categorical else values[k] for k in ks]
                ax.scatter(xs, [metric[k] for k in ks], s=6, alpha=0.6, label=c)
            if categorical:
                ax.set_xticks(range(len(cats)), [str(c) for c in cats])
            ax.set_xlabel(d.path)
            ax.set_ylabel(campaign.report_metric)
            ax.grid(alpha=0.3)
        for ax in list(axes.flat)[n:]:
            ax.set_visible(False)
        axes.flat[0].legend()
        fig.suptitle(f"{campaign.name}: {campaign.report_metric} against each dispersed value")
        _save_figure(fig, out / "scatter.png")
        plt.close(fig)
        names.append("scatter.png")
    return names


def report_markdown(table: CampaignTable, campaign: Campaign, figures: Sequence[str] = ()) -> str:
    """The report as Markdown (module docs)."""
    runs = sorted(set(table.column("run_id")))
    ci, si = table.columns.index("controller"), table.columns.index("status")
    lines = [f"# Campaign {campaign.name}", ""]
    if campaign.description:
        lines += [campaign.description, ""]
    lines += [
        f"{len(runs)} runs stored (master seed {campaign.seed}), base scenario `{campaign.base.name}`, "
        f"controllers {', '.join(campaign.controllers)}; dispersed: "
        + (", ".join(f"`{d.path}` ({d.dist})" for d in campaign.dispersions) or "nothing")
        + ".",
        "",
        "| controller | flown | failed |",
        "|---|---|---|",
    ]
    for c in campaign.controllers:
        mine = [r for r in table.rows if r[ci] == c]
        bad = sum(1 for r in mine if r[si] != "ok")
        lines.append(f"| {c} | {len(mine) - bad} | {bad} |")
    lines += ["", "## Statistics", "", "Over the runs each controller flew; percentiles by linear interpolation.", ""]
    stats = statistics(table, campaign)
    for c, per in stats.items():
        lines += [f"### {c}", "", "| metric | n | mean | std | p50 | p95 | p99 | max |", "|---|---|---|---|---|---|---|---|"]
        for col, s in per.items():
            lines.append(f"| {col} | {int(s['n'])} | " + " | ".join(_fmt(s[k]) for k in ("mean", "std", "p50", "p95", "p99", "max")) + " |")
        lines.append("")
    pairs = paired(table, campaign)
    if pairs:
        lines += ["## Paired comparison", "",
                  f"On the same dispersed runs; A wins a run when its value is lower (ties count one half); ratios A/B, "
                  f"each value raised to {RATIO_FLOOR_DEG:g} deg first (below it an error is numerical noise).", "",
                  "| A | B | metric | runs | A's win rate | median A/B | p95 A/B |", "|---|---|---|---|---|---|---|"]  # fmt: skip
        for p in pairs:
            lines.append(f"| {p['a']} | {p['b']} | {p['metric']} | {p['n']} | {p['win_rate']:.3f} | "
                         f"{_fmt(p['median_ratio'])} | {_fmt(p['p95_ratio'])} |")  # fmt: skip
        lines.append("")
    lines += [f"## Ten worst runs by {campaign.report_metric}", ""]
    paths = [d.path for d in campaign.dispersions]
    for c in campaign.controllers:
        lines += [f"### {c}", "", "| run | seed | " + " | ".join(f"`{p}`" for p in paths) + f" | {campaign.report_metric} | error |",
                  "|---|---|" + "---|" * len(paths) + "---|---|"]  # fmt: skip
        for r in worst_runs(table, campaign, c):
            row = dict(zip(table.columns, r))
            cells = [_fmt(row[p]) for p in paths]
            err = str(row["error"]).replace("|", "\\|")[:120]
            lines.append(f"| {row['run_id']} | {row['seed']} | " + " | ".join(cells) + f" | {_fmt(row[campaign.report_metric])} | {err} |")
        lines.append("")
    if figures:
        lines += ["## Figures", ""] + [f"![{f}]({f})" for f in figures] + [""]
    return "\n".join(lines)


def write_report(table: CampaignTable, campaign: Campaign, out: str | os.PathLike[str], figures: bool = True) -> Path:
    """Write ``report.md`` and the figures into ``out``; returns the Markdown's path."""
    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    names = _figures(table, campaign, directory) if figures else []
    text = report_markdown(table, campaign, names)

    def write(f: IO[bytes]) -> None:
        f.write(text.encode())

    return atomic_write(directory / REPORT_NAME, write)
