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

For the reports in words and pictures: what each metric is and its unit
(:data:`METRIC_LABELS`, :func:`metric_label`) and the unit of a dispersed path
(:func:`parameter_unit`); :func:`read_campaign` reads a store with every run record
checked (a half-written or corrupt record is a ParameterError naming the run and the
field, not a half-drawn report).
"""

from __future__ import annotations

import io
import json
import math
import os
import sqlite3
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path
from typing import IO, Any

import numpy as np

from .._io import atomic_write
from ..errors import ParameterError
from ..learn.controllers import controller_colour
from ..sim.metrics import AXES
from .campaign import STORE_NAME, Campaign, Store
from .run import RunRecord
from .spec import parse_path
from .table import METRICS, CampaignTable, build_table

__all__ = [
    "METRIC_LABELS", "RATIO_FLOOR_DEG", "REPORT_NAME", "StoredCampaign", "metric_label", "paired", "parameter_unit",
    "read_campaign", "statistics", "worst_runs", "write_report",
]  # fmt: skip

REPORT_NAME = "report.md"
#: Metrics of the paired comparison (each axis).
PAIRED_METRICS = ("steady_state_error_deg", "peak_error_deg", "rmse_vs_command_deg", "rmse_vs_disturbance_free_deg")
#: The floor of the paired ratios (deg; every paired metric is an angle): 0.001 deg, an
#: eighth of the smallest error the study resolves (case 1's roll RMSE against the
#: disturbance-free flight with the GPR and no sensor noise, 0.008 deg).
RATIO_FLOOR_DEG = 1e-3

#: What each metric is, its unit, and its tab's title (:mod:`uamgpr.sim.metrics`).
METRIC_LABELS: dict[str, tuple[str, str, str]] = {
    "steady_state_error_deg": ("steady-state error", "deg", "steady-state error"),
    "peak_error_deg": ("peak error", "deg", "peak error"),
    "rmse_vs_command_deg": ("RMSE vs command", "deg", "RMSE vs command"),
    "rmse_vs_disturbance_free_deg": ("RMSE vs the disturbance-free flight", "deg", "RMSE vs disturbance-free"),
    "estimate_rmse_degs2": ("disturbance-estimate RMSE", "deg/s²", "estimate RMSE"),
    "estimate_rmse_first_s_degs2": ("disturbance-estimate RMSE over the first second", "deg/s²", "estimate RMSE, 1st s"),
    "time_above_1deg_s": ("time above 1 deg of error", "s", "time above 1 deg"),
    "control_effort_nm": ("control effort (RMS moment command)", "N·m", "control effort"),
    "saturation_fraction": ("rotor saturation", "fraction of steps", "saturation"),
}
#: Units of the scenario document's keys (Scenario.to_toml: SI, radians, sensors in
#: data-sheet units), by (table, key) and by key.
_UNITS: dict[tuple[str, str] | str, str] = {
    "duration": "s", "rate_hz": "Hz", "cg_offset": "m", "time": "s", "onset": "s", "detection_delay": "s",
    ("steps", "roll"): "rad", ("steps", "pitch"): "rad", ("steps", "yaw"): "rad",
    ("vehicle", "mass"): "kg", ("vehicle", "inertia"): "kg·m²", ("vehicle", "arm"): "m",
    ("vehicle", "actuator_time_constant"): "s", ("vehicle", "thrust_max"): "N", ("vehicle", "torque_coefficient"): "m",
    ("vehicle", "gravity"): "m/s²", ("gains", "tau_outer"): "s", ("gains", "tau_inner"): "s",
    ("disturbance", "rate"): "rad/s²", ("events", "rate"): "rad/s²", ("aero", "rotor_drag"): "N/(m/s)",
    ("aero", "flapping"): "N·m/(m/s)", ("aero", "reference_thrust"): "N", ("aero", "rotor_height"): "m",
    ("aero", "drag_area"): "m²", ("aero", "centre_of_pressure"): "m", ("aero", "air_density"): "kg/m³",
    ("wind", "north"): "m/s", ("wind", "east"): "m/s", ("wind", "down"): "m/s", ("gusts", "amplitude"): "m/s",
    ("gusts", "length"): "m", ("gusts", "speed"): "m/s", ("turbulence", "intensity"): "m/s (W20)",
    ("turbulence", "altitude"): "m", ("turbulence", "airspeed"): "m/s", ("turbulence", "min_airspeed"): "m/s",
    ("turbulence", "direction_deg"): "deg", ("sensors", "gyro_noise_density"): "deg/s/√Hz",
    ("sensors", "gyro_bias_random_walk"): "deg/s/√s", ("sensors", "gyro_bias"): "deg/s",
    ("sensors", "attitude_noise"): "deg", ("sensors", "attitude_bias"): "deg", ("sensors", "delay_steps"): "steps",
    ("events", "mass"): "kg", ("events", "position"): "m",
}  # fmt: skip


def metric_label(column: str) -> tuple[str, str]:
    """("roll peak error", "deg") of a metric column ``AXIS.METRIC``."""
    axis, _, m = column.partition(".")
    label, unit, _ = METRIC_LABELS.get(m, (m, "", m))
    return f"{axis} {label}", unit


def parameter_unit(path: str) -> str:
    """The unit of a dispersed path in the scenario file ("rad", "kg", …; "" when it has none)."""
    names = [t for t in parse_path(path) if isinstance(t, str)]
    if not names:
        return ""
    key = names[-1]
    for table in names[:-1]:
        if (table, key) in _UNITS:
            return _UNITS[(table, key)]
    return _UNITS.get(key, "")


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
                    ax.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=c, color=controller_colour(c))
            label, unit = metric_label(col)
            ax.set_title(f"{axis}")
            ax.set_xlabel(f"{label} ({unit})" if unit else label)
            ax.set_ylabel("fraction of runs ≤ x")
            ax.grid(alpha=0.3)
        axes[0].legend()
        fig.suptitle(f"{campaign.name}: empirical CDF of the {METRIC_LABELS.get(m, (m,))[0]}")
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
                ax.scatter(xs, [metric[k] for k in ks], s=6, alpha=0.6, label=c, color=controller_colour(c))
            if categorical:
                ax.set_xticks(range(len(cats)), [str(c) for c in cats])
            unit = parameter_unit(d.path)
            ax.set_xlabel(f"{d.path} ({unit})" if unit else d.path)
            label, unit = metric_label(campaign.report_metric)
            ax.set_ylabel(f"{label} ({unit})" if unit else label)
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


# ---------------------------------------------------------------------- reading the store


@dataclass(frozen=True)
class StoredCampaign:
    """A campaign store read and checked by :func:`read_campaign`."""

    directory: Path
    campaign: Campaign
    table: CampaignTable
    records: dict[int, RunRecord]


def read_campaign(directory: str | os.PathLike[str]) -> StoredCampaign:
    """The campaign stored in ``directory``, every run record checked (module docs): a
    ParameterError naming the store's field and the run rather than a half-drawn page."""
    d = Path(directory)
    if not d.is_dir():
        raise ParameterError("DIR", f"{os.fspath(d)!r} {'is not a directory' if d.exists() else 'does not exist'}")
    path = d / STORE_NAME
    store = Store.read(d)
    try:
        tables = {r[0] for r in store.conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        if not {"meta", "runs"} <= tables:
            raise ParameterError(str(path), "holds no campaign tables: an empty or half-created store (run the campaign again)")
        for key in ("identity", "spec"):
            if store.meta(key) is None:
                raise ParameterError(f"meta.{key} ({path})", "is missing: a half-created store (run the campaign again)")
        try:
            campaign = store.campaign()
        except ParameterError:
            raise
        except (ValueError, TypeError, KeyError) as e:
            raise ParameterError(f"meta ({path})", f"does not rebuild the stored campaign: {e}") from None
        rows = store.conn.execute("SELECT run_id, seed, status, error, dispersed, results FROM runs ORDER BY run_id").fetchall()
    except sqlite3.DatabaseError as e:
        raise ParameterError(str(path), f"is not a readable campaign store: {e} (corrupt, or not an SQLite file)") from None
    finally:
        store.close()
    if not rows:
        raise ParameterError("DIR", f"{os.fspath(d)!r} holds no finished run yet (fly some: uamgpr campaign run SPEC --out DIR)")
    records = {int(r[0]): _checked_record(r, campaign, path) for r in rows}
    return StoredCampaign(d, campaign, build_table(campaign, records.values()), records)


def _checked_record(row: tuple[Any, ...], campaign: Campaign, path: Path) -> RunRecord:
    """One row of the runs table as a RunRecord, every part the table reads checked."""
    run_id, seed, status, error, dispersed, results = row

    def bad(part: str, problem: str) -> ParameterError:
        return ParameterError(f"run {run_id} {part} ({path})", f"{problem}: a half-written or corrupt record (delete it: "
                              f"sqlite3 {path} 'DELETE FROM runs WHERE run_id = {run_id}', and run the campaign again to fly it)")  # fmt: skip

    def parsed(part: str, text: Any) -> Any:
        try:
            return json.loads(text)
        except (TypeError, ValueError) as e:
            raise bad(part, f"is not valid JSON ({e})") from None

    if not isinstance(seed, int):
        raise bad("seed", f"is {seed!r}, not a whole number")
    if status not in ("ok", "failed") or not isinstance(error, str):
        raise bad("status", f"is {status!r} (error {error!r}), not ok or failed with its error")
    values = parsed("dispersed", dispersed)
    if not isinstance(values, dict):
        raise bad("dispersed", f"is a JSON {type(values).__name__}, not an object")
    for d in campaign.dispersions:
        v = values.get(d.path)
        if v is None or isinstance(v, (dict, list)):
            raise bad(f"dispersed[{d.path!r}]", "is missing" if v is None else f"is {v!r}, not a scalar")
    res = parsed("results", results)
    if not isinstance(res, dict):
        raise bad("results", f"is a JSON {type(res).__name__}, not an object")
    for c in campaign.controllers:
        entry = res.get(c)
        if not isinstance(entry, dict) or ("metrics" not in entry and not isinstance(entry.get("error"), str)):
            raise bad(f"results.{c}", "is missing" if entry is None else "has neither metrics nor an error")
        if "metrics" not in entry:
            if status == "ok":
                raise bad(f"results.{c}", "is an error in a run whose status is ok")
            continue
        metrics = entry["metrics"]
        for axis in AXES:
            m = metrics.get(axis) if isinstance(metrics, dict) else None
            if not isinstance(m, dict):
                raise bad(f"results.{c}.metrics.{axis}", "is missing")
            for k in METRICS:
                v = m.get(k)
                if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)):
                    raise bad(f"results.{c}.metrics.{axis}.{k}", f"is {v!r}, not a finite number")
    return RunRecord(int(run_id), seed, status, error, values, res)
