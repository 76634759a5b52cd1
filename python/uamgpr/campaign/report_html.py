"""The report of a Monte Carlo campaign as one self-contained HTML page (``uamgpr campaign
report DIR --html``, issue 21): bokeh's JavaScript inline, no network.

On the page, top to bottom: the campaign (name, description, runs, master seed, base
scenario; the controllers with their colours, runs flown and failed and the report
metric's median, p95 and worst; the dispersions with their units); the empirical CDF of
every metric per controller and axis (one tab per metric); the report metric against
each dispersed value; the statistics per metric, axis and controller and the paired
comparison, the same numbers as the Markdown report
(:func:`~uamgpr.campaign.report.statistics`, :func:`~uamgpr.campaign.report.paired`);
the worst runs of each controller by the report metric; the flight reports.
Every plot zooms (wheel, box) and pans; hovering a point gives its run id, controller,
dispersed values (in the scenario file's units, angles also in deg) and value; a click on
a legend entry hides that controller. Each controller has its own colour and marker, the
same in every panel and in every campaign (its place in
:data:`~uamgpr.learn.controllers.CAMPAIGN_CONTROLLERS`).

Click-through: a run with a flight report (ringed points, and the links of the tables)
opens ``runs/<run id>_<controller>.html`` beside the page: the run flown again from its
record (:func:`~uamgpr.campaign.run.replay_run`, as ``uamgpr campaign replay`` flies it)
drawn by :func:`uamgpr.sim.report_html.flight_report_html`, with its disturbance-free
flight underneath and a header saying whether the replayed metrics are the recorded
ones bit for bit. Replaying every run of a large campaign would take as long as the
campaign, so the ``worst`` runs of each controller are replayed (failed runs are not: a
failed record has no flight), and any run named in ``replay``; the others are not linked
(their hover says so).

Size: one ColumnDataSource per controller (two: its runs without and with a flight
report) holds every run's values for every plot, compressed by bokeh; an ECDF's line holds
at most :data:`MAX_ECDF_VERTICES` of the sorted values (all of them below that). Up to
:data:`ECDF_POINTS_UP_TO` runs of a controller, its ECDFs also draw every run as a point
(about 0.7 MB per thousand runs and controller); above, the line and the runs with a
flight report only, every run staying a point of the scatters (10 000 runs of three
controllers: 5 MB, bokeh's 1.3 MB included).

Bad input (:func:`~uamgpr.campaign.report.read_campaign`): a missing directory or store, a store that is not one
or is half-created, no finished run, a half-written or corrupt run record: a
:class:`~uamgpr.errors.ParameterError` naming the store's field and the run. Nothing is
written half: the page and its flight reports are written together, atomically
(:func:`uamgpr._io.atomic_write_all`): a failure leaves every file as it was.
"""

from __future__ import annotations

import html
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import IO, Any

import numpy as np

from .._io import atomic_write_all
from ..errors import ParameterError
from ..learn.controllers import CAMPAIGN_CONTROLLERS, MODEL_CONTROLLERS, controller_colour
from ..sim.metrics import AXES
from .campaign import STRUCTURE, Campaign, Store
from .report import (
    METRIC_LABELS, RATIO_FLOOR_DEG, StoredCampaign, _fmt, metric_label, paired, parameter_unit, read_campaign, statistics,
    worst_runs,
)  # fmt: skip
from .run import Replay, replay_run
from .table import METRICS, CampaignTable, metric_columns

__all__ = [
    "ECDF_POINTS_UP_TO", "HTML_NAME", "MAX_ECDF_VERTICES", "METRIC_LABELS", "RUNS_DIR", "WORST", "FlightLink",
    "HtmlReport", "StoredCampaign", "campaign_report_html", "controller_style", "ecdf", "flight_report_name",
    "metric_label", "parameter_unit", "read_campaign", "write_html_report",
]  # fmt: skip

HTML_NAME = "report.html"
#: The flight reports' folder, beside the page.
RUNS_DIR = "runs"
#: Runs of each controller replayed into a flight report by default (the worst by the report metric).
WORST = 10
#: Most vertices of one ECDF line (the sorted values at evenly spaced ranks above that).
MAX_ECDF_VERTICES = 1000
#: Up to this many runs of a controller, its ECDFs draw every run as a point (hover: the
#: run); above, the line only (hover: value and fraction) and the runs with a flight report.
ECDF_POINTS_UP_TO = 2000
_MARKERS = ("circle", "square", "triangle", "diamond", "inverted_triangle", "hex", "star", "square_pin", "circle_cross", "plus")


def controller_style(controller: str) -> tuple[str, str]:
    """(colour, marker) of ``controller``: the registry's colour
    (:func:`~uamgpr.learn.controllers.controller_colour`, the same in every figure the
    project draws) and a marker of its own, the same in every panel and every campaign."""
    k = CAMPAIGN_CONTROLLERS.index(controller) if controller in CAMPAIGN_CONTROLLERS else len(CAMPAIGN_CONTROLLERS)
    return controller_colour(controller), _MARKERS[k % len(_MARKERS)]


def flight_report_name(run_id: int, controller: str) -> str:
    """The file of run ``run_id``'s flight report with ``controller``, in :data:`RUNS_DIR`."""
    return f"{run_id}_{controller}.html"


def ecdf(values: Sequence[float | None]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The empirical CDF of the values that are not None: (the sorted values, (k + 1)/n
    for the k-th of them, and for each value in the order given the fraction of the
    values at or below it, NaN for None)."""
    v = np.array([np.nan if x is None else x for x in values], dtype=np.float64)
    ok = ~np.isnan(v)
    xs = np.sort(v[ok])
    n = max(len(xs), 1)
    each = np.full(len(v), np.nan)
    each[ok] = np.searchsorted(xs, v[ok], side="right") / n
    return xs, (np.arange(len(xs)) + 1.0) / n, each


# ---------------------------------------------------------------------- the page


@dataclass(frozen=True)
class FlightLink:
    """A run's flight report: ``url`` relative to the page, and the metrics whose replayed
    value differs from the record (empty: identical bit for bit)."""

    run_id: int
    controller: str
    url: str
    differences: tuple[str, ...] = ()


_CSS = """
<style>
  body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0 24px 48px; color: #222;
         line-height: 1.4; height: auto; }
  h1 { margin: 18px 0 4px; font-size: 26px; } h2 { margin: 32px 0 8px; border-bottom: 1px solid #ccc; padding-bottom: 4px; }
  h3 { margin: 18px 0 4px; }
  table { border-collapse: collapse; margin: 6px 0 14px; font-size: 13px; }
  th, td { border: 1px solid #d8d8d8; padding: 2px 8px; text-align: right; vertical-align: top; }
  th { background: #f3f3f3; } .l { text-align: left; } tr.first td { border-top: 2px solid #999; }
  .sw { display: inline-block; width: 11px; height: 11px; border-radius: 2px; margin-right: 5px; vertical-align: -1px; }
  .note { color: #444; font-size: 13.5px; max-width: 80em; } .nav { font-size: 14px; } code { font-size: 12.5px; } .bad { color: #b00; }
</style>
"""

# bokeh's file template extends this (it puts "{% extends base %}" in front).
_TEMPLATE = """{% from macros import embed %}
{% block postamble %}{{ css }}{% endblock %}
{% block contents %}
{{ top }}
{{ embed(roots.ecdf) }}
{{ middle }}
{% if has_scatter %}{{ embed(roots.scatter) }}{% endif %}
{{ bottom }}
{% endblock %}
"""


_SECTIONS = (("ecdf", "empirical CDFs"), ("scatter", "against the dispersed values"), ("statistics", "statistics"),
             ("paired", "paired comparison"), ("worst", "worst runs"), ("flights", "flight reports"))  # fmt: skip


def _e(v: Any) -> str:
    return html.escape(str(v))


def _ctrl(c: str) -> str:
    return f'<span class="sw" style="background:{controller_style(c)[0]}"></span>{_e(c)}'


def _num(v: Any) -> str:
    """A table cell of a number: 4 significant digits shown (as in the Markdown report),
    the exact value in ``data-value``."""
    if v is None:
        return "<td>–</td>"
    return f'<td data-value="{_e(repr(v))}">{_e(_fmt(v))}</td>'


def _value_text(v: Any, unit: str) -> str:
    if isinstance(v, float) and unit in ("rad", "rad/s²"):
        return f"{v:.4g} {unit} ({math.degrees(v):.4g} {unit.replace('rad', 'deg')})"
    return f"{_fmt(v)} {unit}".rstrip()


def campaign_report_html(
    table: CampaignTable, campaign: Campaign, *, flights: Mapping[tuple[int, str], FlightLink] | None = None,
    worst: int = WORST, source: str = "",
) -> str:  # fmt: skip
    """The page (module docs) of ``table``, the campaign's stored runs, as one HTML
    document. ``flights``: the flight reports written beside it, by (run id, controller);
    ``worst``: how many of each controller's worst runs were replayed (listed: at least
    ten); ``source``: the store's directory, shown."""
    from bokeh.embed import file_html
    from bokeh.models import Column, TabPanel, Tabs
    from bokeh.resources import INLINE

    for col in ("run_id", "seed", "controller", "status", "error", campaign.report_metric):
        if col not in table.columns:
            raise ParameterError("table", f"has no column {col!r}: not a campaign's table")
    if not table.rows:
        raise ParameterError("table", "has no runs: a campaign report needs at least one stored run")
    links = dict(flights or {})
    plots = _Plots(table, campaign, links)
    shown = [m for m in METRICS if plots.has(m)]
    tabs = [TabPanel(child=plots.ecdf_row(m), title=METRIC_LABELS[m][2]) for m in shown]
    report = campaign.report_metric.split(".")[1]
    active = shown.index(report) if report in shown else 0
    ecdf_root = Tabs(tabs=tabs, active=active, sizing_mode="stretch_width", name="ecdf")
    scatter = plots.scatters()
    models: list[Any] = [ecdf_root]
    if scatter is not None:
        models.append(Column(children=scatter, sizing_mode="stretch_width", name="scatter"))
    top = _summary(table, campaign, links, source) + _ecdf_intro(campaign, worst, links)
    middle = _scatter_intro(campaign, scatter is not None)
    bottom = (_statistics(table, campaign) + _paired(table, campaign) + _worst(table, campaign, links, worst)
              + _flight_list(table, campaign, links))  # fmt: skip
    title = f"Campaign {campaign.name}: report"
    variables = {"css": _CSS, "top": top, "middle": middle, "bottom": bottom, "has_scatter": scatter is not None}
    return file_html(models, INLINE, title, template=_TEMPLATE, template_variables=variables)


def _summary(table: CampaignTable, campaign: Campaign, links: Mapping[tuple[int, str], FlightLink], source: str) -> str:
    runs = sorted(set(table.column("run_id")))
    base = campaign.base
    out = [f"<h1>Campaign {_e(campaign.name)}</h1>"]
    if campaign.description:
        out.append(f"<p>{_e(campaign.description)}</p>")
    try:
        from importlib.metadata import version

        made = f"uamgpr {version('uamgpr')}"
    except Exception:  # noqa: BLE001 - the version is a courtesy
        made = "uamgpr"
    out.append(
        f'<p class="note">{len(runs)} runs stored of {campaign.runs} (master seed {campaign.seed})'
        + (f" in <code>{_e(source)}</code>" if source else "")
        + f"; base scenario <b>{_e(base.name)}</b> ({_e(base.description)}; {base.duration:g} s at {base.rate_hz:g} Hz); "
        f"report metric <b>{_e(campaign.report_metric)}</b>. Written by {_e(made)}.</p>"
    )
    out.append("<p class='nav'>" + " · ".join(f"<a href='#{a}'>{t}</a>" for a, t in _SECTIONS) + "</p>")
    stats = statistics(table, campaign)
    m = campaign.report_metric
    out.append(f"<table class='headline'><tr><th class='l'>controller</th><th>runs flown</th><th>failed</th>"
               f"<th>{_e(m)} p50</th><th>p95</th><th>max</th><th>flight reports</th></tr>")  # fmt: skip
    ci, si = table.columns.index("controller"), table.columns.index("status")
    for c in campaign.controllers:
        mine = [r for r in table.rows if r[ci] == c]
        bad = sum(1 for r in mine if r[si] != "ok")
        n = sum(1 for k in links if k[1] == c)
        s = stats.get(c, {}).get(m)
        cells = "".join(_num(None if s is None else s[k]) for k in ("p50", "p95", "max"))
        out.append(f"<tr><td class='l'>{_ctrl(c)}</td><td>{len(mine) - bad}</td><td>{bad}</td>{cells}<td>{n}</td></tr>")
    out.append(f"</table><p class='note'>{_e(metric_label(m)[0])} in {_e(metric_label(m)[1])}; every metric in "
               "<a href='#statistics'>the statistics</a>.</p>")
    if campaign.dispersions:
        out.append("<table><tr><th class='l'>dispersed (scenario file path)</th><th class='l'>distribution</th>"
                   "<th class='l'>parameters</th><th class='l'>unit</th></tr>")  # fmt: skip
        for d in campaign.dispersions:
            unit = parameter_unit(d.path)
            params = [f"{k} = {_value_text(getattr(d, k), unit)}" for k in ("low", "high", "mean", "std") if getattr(d, k) is not None]
            if d.values is not None:
                params.append("values " + ", ".join(_fmt(v) for v in d.values))
            if d.weights is not None:
                params.append("weights " + ", ".join(_fmt(w) for w in d.weights))
            if d.dist == "seed":
                params.append("a noise seed per run")
            out.append(f"<tr><td class='l'><code>{_e(d.path)}</code></td><td class='l'>{_e(d.dist)}</td>"
                       f"<td class='l'>{_e('; '.join(params))}</td><td class='l'>{_e(unit or '–')}</td></tr>")  # fmt: skip
        out.append("</table>")
    else:
        out.append("<p class='note'>Nothing is dispersed: every run flies the base scenario.</p>")
    return "\n".join(out)


def _statistics(table: CampaignTable, campaign: Campaign) -> str:
    stats = statistics(table, campaign)
    out = ["<h2 id='statistics'>Statistics</h2>",
           "<p class='note'>Over the runs each controller flew (failed runs are counted, not averaged); percentiles by "
           "linear interpolation; the same numbers as <code>uamgpr campaign report DIR</code> (report.md).</p>",
           "<table class='stats'><tr><th class='l'>metric</th><th class='l'>unit</th><th class='l'>controller</th><th>n</th>"
           "<th>failed</th><th>mean</th><th>std</th><th>p50</th><th>p95</th><th>p99</th><th>max</th></tr>"]  # fmt: skip
    for col in metric_columns():
        have = [c for c in campaign.controllers if col in stats.get(c, {})]
        for i, c in enumerate(have):
            s = stats[c][col]
            head = ""
            if i == 0:
                label, unit = metric_label(col)
                head = (f"<td class='l' rowspan='{len(have)}' title='{_e(label)}'><code>{_e(col)}</code></td>"
                        f"<td class='l' rowspan='{len(have)}'>{_e(unit)}</td>")  # fmt: skip
            cells = "".join(_num(s[k]) for k in ("mean", "std", "p50", "p95", "p99", "max"))
            out.append(f"<tr{' class=first' if i == 0 else ''} data-metric='{_e(col)}' data-controller='{_e(c)}'>{head}"
                       f"<td class='l'>{_ctrl(c)}</td><td>{int(s['n'])}</td><td>{int(s['failed'])}</td>{cells}</tr>")  # fmt: skip
    out.append("</table>")
    return "\n".join(out)


def _paired(table: CampaignTable, campaign: Campaign) -> str:
    pairs = paired(table, campaign)
    if not pairs:
        return ""
    out = ["<h2 id='paired'>Paired comparison</h2>",
           f"<p class='note'>On the same dispersed runs; A wins a run when its value is lower (ties count one half); "
           f"ratios A/B, each value raised to {RATIO_FLOOR_DEG:g} deg first (below it an error is numerical noise).</p>",
           "<table class='paired'><tr><th class='l'>A</th><th class='l'>B</th><th class='l'>metric</th><th>runs</th>"
           "<th>A's win rate</th><th>median A/B</th><th>p95 A/B</th></tr>"]  # fmt: skip
    for p in pairs:
        out.append(f"<tr><td class='l'>{_ctrl(p['a'])}</td><td class='l'>{_ctrl(p['b'])}</td><td class='l'><code>"
                   f"{_e(p['metric'])}</code></td><td>{p['n']}</td><td data-value='{p['win_rate']!r}'>{p['win_rate']:.3f}</td>"
                   f"{_num(p['median_ratio'])}{_num(p['p95_ratio'])}</tr>")  # fmt: skip
    out.append("</table>")
    return "\n".join(out)


def _how_to_read(worst: int, links: Mapping[tuple[int, str], FlightLink]) -> str:
    how = ("Wheel to zoom, drag to pan, box to zoom to a region, reset to come back; a click on a legend entry hides "
           "that controller. Hover a point for its run, dispersed values and value.")  # fmt: skip
    if links:
        which = f"the {worst} worst runs of each controller by the report metric and any run named with --replay"
        how += f" Ringed points have a flight report ({which if worst else 'the runs named with --replay'}): click one to open it."
    return how


def _ecdf_intro(campaign: Campaign, worst: int, links: Mapping[tuple[int, str], FlightLink]) -> str:
    return ("<h2 id='ecdf'>Empirical CDFs</h2><p class='note'>One tab per metric, one panel per axis: the fraction of "
            "each controller's runs whose value is at most x (a curve to the left is better). Axes on a log scale are "
            f"marked so. {_e(_how_to_read(worst, links))}</p>")  # fmt: skip


def _scatter_intro(campaign: Campaign, any_scatter: bool) -> str:
    label, unit = metric_label(campaign.report_metric)
    text = f"<h2 id='scatter'>{_e(label)} against each dispersed value</h2>"
    if not any_scatter:
        return text + "<p class='note'>Nothing to plot: no dispersed value other than noise seeds.</p>"
    seeds = [d.path for d in campaign.dispersions if d.dist == "seed"]
    note = "Dispersed values in the scenario file's units; categories spread sideways so that points do not hide each other."
    if seeds:
        note += f" Noise seeds ({', '.join(seeds)}) have no order to plot against: they are in the hover."
    return text + f"<p class='note'>{_e(note)}</p>"


def _worst(table: CampaignTable, campaign: Campaign, links: Mapping[tuple[int, str], FlightLink], worst: int) -> str:
    listed = max(worst, 10)
    label, unit = metric_label(campaign.report_metric)
    paths = [d.path for d in campaign.dispersions]
    out = [f"<h2 id='worst'>The {listed} worst runs of each controller by {_e(campaign.report_metric)}</h2>",
           "<p class='note'>Failed runs first. Replay any run: <code>uamgpr campaign replay DIR RUN_ID --controller NAME "
           "--out run.npz</code>, or give it a flight report here: <code>--replay RUN_ID</code>.</p>"]  # fmt: skip
    head = "".join(f"<th class='l'><code>{_e(p)}</code>" + (f" ({_e(parameter_unit(p))})" if parameter_unit(p) else "")
                   + "</th>" for p in paths)  # fmt: skip
    for c in campaign.controllers:
        out.append(f"<h3>{_ctrl(c)}</h3>")
        out.append(f"<table class='worst' data-controller='{_e(c)}'><tr><th>run</th><th>seed</th>{head}"
                   f"<th>{_e(campaign.report_metric)} ({_e(unit)})</th><th class='l'>flight report</th>"
                   "<th class='l'>error</th></tr>")  # fmt: skip
        for r in worst_runs(table, campaign, c, listed):
            row = dict(zip(table.columns, r))
            link = links.get((row["run_id"], c))
            if link is not None:
                cell = f"<a href='{_e(link.url)}'>open</a>" + (
                    f" <span class='bad'>(replay differs: {_e(', '.join(link.differences))})</span>" if link.differences else "")
            else:
                cell = "– (failed: no flight)" if row["status"] != "ok" else "– (not replayed)"
            cells = "".join(f"<td class='l'>{_e(_value_text(row[p], parameter_unit(p)))}</td>" for p in paths)
            out.append(f"<tr><td>{row['run_id']}</td><td>{row['seed']}</td>{cells}{_num(row[campaign.report_metric])}"
                       f"<td class='l'>{cell}</td><td class='l'>{_e(str(row['error'])[:200])}</td></tr>")  # fmt: skip
        out.append("</table>")
    return "\n".join(out)


def _flight_list(table: CampaignTable, campaign: Campaign, links: Mapping[tuple[int, str], FlightLink]) -> str:
    if not links:
        return ("<h2 id='flights'>Flight reports</h2><p class='note'>None: no run was replayed (--worst 0 and no "
                "--replay).</p>")  # fmt: skip
    mi = table.columns.index(campaign.report_metric)
    value = {(r[0], r[2]): r[mi] for r in table.rows}
    out = ["<h2 id='flights'>Flight reports</h2>",
           "<p class='note'>Each run flown again from its record; the replayed metrics are compared with the recorded "
           "ones bit for bit.</p>",
           f"<table class='flights'><tr><th>run</th><th class='l'>controller</th><th>{_e(campaign.report_metric)}</th>"
           "<th class='l'>flight report</th><th class='l'>replay</th></tr>"]  # fmt: skip
    for (run_id, c), link in sorted(links.items(), key=lambda kv: (campaign.controllers.index(kv[0][1]), kv[0][0])):
        check = ("<span class='bad'>differs from the record: " + _e(", ".join(link.differences)) + "</span>"
                 if link.differences else "identical to the record")  # fmt: skip
        out.append(f"<tr><td>{run_id}</td><td class='l'>{_ctrl(c)}</td>{_num(value.get((run_id, c)))}"
                   f"<td class='l'><a href='{_e(link.url)}'>{_e(link.url)}</a></td><td class='l'>{check}</td></tr>")  # fmt: skip
    out.append("</table>")
    return "\n".join(out)


class _Plots:
    """The bokeh panels: per controller one source of its runs without a flight report
    and one of those with one, shared by every panel."""

    def __init__(self, table: CampaignTable, campaign: Campaign, links: Mapping[tuple[int, str], FlightLink]) -> None:
        from bokeh.models import ColumnDataSource, CustomJSHover

        self.campaign = campaign
        cols = table.columns
        ci, ri = cols.index("controller"), cols.index("run_id")
        self.metrics = [c for c in metric_columns() if c in cols]
        self.params = list(campaign.dispersions)
        self.numeric = [all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in table.column(d.path))
                        and d.dist != "seed" for d in self.params]  # fmt: skip
        self.sources: dict[str, tuple[Any, Any]] = {}
        self.values: dict[tuple[str, str], list[Any]] = {}
        self.points: dict[str, bool] = {}
        for c in campaign.controllers:
            rows = [r for r in table.rows if r[ci] == c]
            self.points[c] = len(rows) <= ECDF_POINTS_UP_TO
            linked = np.array([(int(r[ri]), c) in links for r in rows], dtype=bool)
            data: dict[str, Any] = {"run": np.array([r[ri] for r in rows], dtype=np.int32)}
            only_linked: set[str] = set()  # columns the runs without a flight report do not need
            for j, d in enumerate(self.params):
                k = cols.index(d.path)
                if self.numeric[j]:
                    data[f"p{j}"] = np.array([r[k] for r in rows], dtype=np.float64)
                else:
                    data[f"p{j}"] = [_category(r[k]) for r in rows]
            for i, col in enumerate(self.metrics):
                k = cols.index(col)
                v = [r[k] for r in rows]
                if all(x is None for x in v):
                    continue
                self.values[(c, col)] = v
                data[f"m{i}"] = np.array([np.nan if x is None else x for x in v], dtype=np.float64)
                data[f"e{i}"] = ecdf(v)[2].astype(np.float32)
                if not self.points[c]:
                    only_linked.add(f"e{i}")
                    if col != campaign.report_metric:  # the scatters' y
                        only_linked.add(f"m{i}")
            plain = ColumnDataSource({k: _take(v, ~linked) for k, v in data.items() if k not in only_linked}, name=f"runs:{c}")
            with_report = {k: _take(v, linked) for k, v in data.items()}
            with_report["url"] = [links[(int(r[ri]), c)].url for r, ok in zip(rows, linked) if ok]
            self.sources[c] = (plain, ColumnDataSource(with_report, name=f"flights:{c}"))
        self.formatters: dict[str, Any] = {}
        self.param_tips: list[tuple[str, str]] = []
        for j, d in enumerate(self.params):
            unit = parameter_unit(d.path)
            field = f"@{{p{j}}}"
            if not self.numeric[j]:
                self.param_tips.append((d.path, field))
            elif unit in ("rad", "rad/s²"):
                deg = unit.replace("rad", "deg")
                self.formatters[field] = CustomJSHover(
                    code=f"return value.toPrecision(5) + ' {unit} (' + (value * 180 / Math.PI).toPrecision(4) + ' {deg})'")
                self.param_tips.append((d.path, field + "{custom}"))
            else:
                self.formatters[field] = "printf"
                self.param_tips.append((d.path, field + "{%.5g}" + (f" {unit}" if unit else "")))

    def has(self, metric: str) -> bool:
        return any((c, f"{a}.{metric}") in self.values for c in self.campaign.controllers for a in AXES)

    def _figure(self, title: str, x_label: str, y_label: str, values: Iterable[float], axis: str = "x", **kw: Any) -> Any:
        from bokeh.plotting import figure

        v = np.array([x for x in values if x is not None], dtype=np.float64)
        # Log when the values span three decades or more (bokeh's log ticks over fewer crowd).
        log = len(v) > 1 and bool(np.all(v > 0)) and v.max() / v.min() >= 1000.0
        if log:
            kw[f"{axis}_axis_type"] = "log"
            if axis == "x":
                x_label += ", log scale"
            else:
                y_label += ", log scale"
        p = figure(title=title, height=300, sizing_mode="stretch_width", tools="pan,wheel_zoom,box_zoom,reset,save",
                   x_axis_label=x_label, y_axis_label=y_label, **kw)  # fmt: skip
        p.toolbar.logo = None
        return p

    def _tips(self, value_col: str, value_field: str, extra: list[tuple[str, str]], linked: bool) -> list[tuple[str, str]]:
        label, unit = metric_label(value_col)
        tips = [("run", "@run"), ("controller", "$name"), (value_col, f"{value_field}{{%.4g}} {unit}"), *extra, *self.param_tips]
        report = "@url (click the point to open it)" if linked else "none (only the worst runs and --replay runs are replayed)"
        return tips + [("flight report", report)]

    def _points(self, p: Any, x: Any, y: str, value_col: str, extra: list[tuple[str, str]], formatters: dict[str, Any]) -> None:
        """Every run of every controller as points (x, y), with hover and click-through."""
        from bokeh.models import HoverTool, OpenURL, TapTool

        plain_r, linked_r = [], []
        for c in self.campaign.controllers:
            colour, marker = controller_style(c)
            plain, linked = self.sources[c]
            if y not in linked.data:
                continue
            n = len(plain.data["run"]) + len(linked.data["run"])
            size, alpha = (7, 0.7) if n <= 200 else (5, 0.5) if n <= 2000 else (3, 0.35)
            if y in plain.data:
                plain_r.append(p.scatter(x=x, y=y, source=plain, marker=marker, size=size, fill_color=colour, line_color=colour,
                                         fill_alpha=alpha, line_alpha=alpha, legend_label=c, name=c))  # fmt: skip
            if len(linked.data["run"]):
                r = p.scatter(x=x, y=y, source=linked, marker=marker, size=11, fill_color=colour, line_color="#000000",
                              line_width=1.5, legend_label=c, name=c)  # fmt: skip
                r.nonselection_glyph = r.glyph.clone()  # a click opens the report and fades nothing
                linked_r.append(r)
        fmt = {f"@{{{y}}}": "printf", **formatters, **self.formatters}
        if plain_r:
            p.add_tools(HoverTool(renderers=plain_r, tooltips=self._tips(value_col, f"@{{{y}}}", extra, False), formatters=fmt))
        if linked_r:
            p.add_tools(HoverTool(renderers=linked_r, tooltips=self._tips(value_col, f"@{{{y}}}", extra, True), formatters=fmt))
            p.add_tools(TapTool(renderers=linked_r, callback=OpenURL(url="@url")))

    def ecdf_row(self, metric: str) -> Any:
        from bokeh.layouts import row
        from bokeh.models import ColumnDataSource, HoverTool

        panels = []
        for axis in AXES:
            col = f"{axis}.{metric}"
            i = self.metrics.index(col)
            label, unit = metric_label(col)
            vals = [v for c in self.campaign.controllers for v in self.values.get((c, col), ())]
            p = self._figure(f"{axis}: {METRIC_LABELS[metric][0]}", f"{label} ({unit})", "fraction of runs ≤ x", vals,
                             y_range=(-0.02, 1.02))  # fmt: skip
            vertices: list[Any] = []
            for c in self.campaign.controllers:
                if (c, col) not in self.values:
                    continue
                xs, ys, _ = ecdf(self.values[(c, col)])
                if len(xs) > MAX_ECDF_VERTICES:
                    keep = np.unique(np.round(np.linspace(0, len(xs) - 1, MAX_ECDF_VERTICES)).astype(np.int64))
                    xs, ys = xs[keep], ys[keep]
                line = ColumnDataSource({"x": xs, "y": ys}, name=f"ecdf:{c}:{col}")
                p.step(x="x", y="y", source=line, mode="after", line_color=controller_style(c)[0], line_width=2, legend_label=c)
                if not self.points[c]:  # too many runs for a point each: hover the line's vertices
                    vertices.append(p.scatter(x="x", y="y", source=line, size=7, fill_alpha=0, line_alpha=0, legend_label=c, name=c))
            if vertices:
                p.add_tools(HoverTool(renderers=vertices, formatters={"@x": "printf"}, tooltips=[
                    ("controller", "$name"), (col, f"@x{{%.4g}} {unit}"), ("fraction of runs ≤ it", "@y{0.000}"),
                    ("runs", "too many for a point each here: single runs are in the scatters below")]))  # fmt: skip
            self._points(p, f"m{i}", f"e{i}", col, [("fraction of runs ≤ it", f"@{{e{i}}}{{0.000}}")], {})
            _legend_above(p)
            panels.append(p)
        return row(*panels, sizing_mode="stretch_width")

    def scatters(self) -> list[Any] | None:
        from bokeh.layouts import row
        from bokeh.models import FactorRange, Spacer
        from bokeh.transform import jitter

        report = self.campaign.report_metric
        if report not in self.metrics:
            return None
        i = self.metrics.index(report)
        label, unit = metric_label(report)
        vals = [v for c in self.campaign.controllers for v in self.values.get((c, report), ())]
        figs = []
        for j, d in enumerate(self.params):
            if d.dist == "seed":
                continue
            p_unit = parameter_unit(d.path)
            x_label = f"{d.path}" + (f" ({p_unit})" if p_unit else "")
            if self.numeric[j]:
                p = self._figure(f"{label} against {d.path}", x_label, f"{label} ({unit})", vals, axis="y")
                x: Any = f"p{j}"
            else:
                cats = sorted({v for c in self.campaign.controllers for s in self.sources[c] for v in s.data[f"p{j}"]})
                p = self._figure(f"{label} against {d.path}", x_label, f"{label} ({unit})", vals, axis="y",
                                 x_range=FactorRange(factors=cats))  # fmt: skip
                x = jitter(f"p{j}", width=0.5, range=p.x_range)
            self._points(p, x, f"m{i}", report, [], {})
            _legend_above(p)
            figs.append(p)
        if not figs:
            return None
        # Three panels a row, the last row filled with spacers so that its panels keep their width.
        figs += [Spacer(sizing_mode="stretch_width", height=300) for _ in range(-len(figs) % 3)]
        return [row(*figs[k : k + 3], sizing_mode="stretch_width") for k in range(0, len(figs), 3)]


def _legend_above(p: Any) -> None:
    """The legend in one line above the plot (never over the points); a click on an entry
    hides that controller."""
    if p.legend:
        legend = p.legend[0]
        legend.orientation = "horizontal"
        legend.click_policy = "hide"
        legend.margin = 0
        legend.padding = 2
        p.add_layout(legend, "above")


def _category(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def _take(v: Any, mask: np.ndarray) -> Any:
    if isinstance(v, np.ndarray):
        return v[mask]
    return [x for x, m in zip(v, mask) if m]


# ---------------------------------------------------------------------- writing


@dataclass(frozen=True)
class HtmlReport:
    """What :func:`write_html_report` wrote: the page and its flight reports."""

    path: Path
    flights: dict[tuple[int, str], FlightLink]

    @property
    def differing(self) -> list[FlightLink]:
        """The flight reports whose replayed metrics differ from the record."""
        return [f for f in self.flights.values() if f.differences]


def _replays(stored: StoredCampaign, worst: int, replay: Sequence[int]) -> list[tuple[int, str]]:
    """(run id, controller) of every flight report: each controller's ``worst`` worst
    runs that flew, then the runs of ``replay`` with each controller that flew them."""
    table, campaign = stored.table, stored.campaign
    si = table.columns.index("status")
    wanted: list[tuple[int, str]] = []
    for c in campaign.controllers:
        wanted += [(int(r[0]), c) for r in worst_runs(table, campaign, c, worst) if r[si] == "ok"] if worst > 0 else []
    for k in replay:
        rec = stored.records.get(k)
        if rec is None:
            raise ParameterError("--replay", f"run {k} is not stored in {os.fspath(stored.directory)!r}")
        wanted += [(k, c) for c in campaign.controllers if "metrics" in rec.results.get(c, {})]
    return list(dict.fromkeys(wanted))


def _flight_page(replay: Replay, nominal: Any, campaign: Campaign, back: str) -> str:
    """The flight report of one replayed run with a header: the campaign, the run, its
    dispersed values, and whether the replay is the record."""
    from ..sim.report_html import flight_report_html

    rec = replay.record
    title = f"{campaign.name}: run {rec.run_id} flown again with {replay.controller}"
    page = flight_report_html(replay.result, nominal, title=title)
    values = "; ".join(f"<code>{_e(p)}</code> = {_e(_value_text(v, parameter_unit(p)))}" for p, v in rec.values.items())
    diff = replay.differences()
    check = (f"<b style='color:#b00'>the replayed metrics differ from the record: {_e(', '.join(diff))}</b>" if diff
             else "every replayed metric is the recorded one, bit for bit")  # fmt: skip
    label, unit = metric_label(campaign.report_metric)
    axis, _, m = campaign.report_metric.partition(".")
    metric = replay.metrics.get(axis, {}).get(m)
    result = replay.result
    no_band = ""
    if replay.controller in MODEL_CONTROLLERS and not np.any(result.estimate_variance):
        no_band = (" The estimate has no ±2σ band: a campaign flies the GPs' posterior mean only, without its "
                   "variance, and so does this replay.")  # fmt: skip
    header = (
        "<div style='font-family: system-ui, sans-serif; margin: 10px 24px; font-size: 14px; line-height: 1.4'>"
        f"<p><a href='{_e(back)}'>← campaign {_e(campaign.name)}</a></p><h2 style='margin: 4px 0'>{_e(title)}</h2>"
        f"<p>Run seed {rec.seed}. Dispersed: {values or 'nothing'}.</p>"
        f"<p>{_e(label)}: {_e(_fmt(metric))} {_e(unit)}; {check}. Underneath the attitude, in grey: the disturbance-free "
        f"flight of the same commands (the reference of rmse_vs_disturbance_free_deg).{_e(no_band)}</p></div>"
    )
    at = page.index("<body>", page.index("</head>")) + len("<body>")
    return page[:at] + "\n" + header + page[at:]


def write_html_report(
    directory: str | os.PathLike[str], out: str | os.PathLike[str] | None = None, *, worst: int = WORST,
    replay: Sequence[int] = (), log: Callable[[str], None] | None = None,
) -> HtmlReport:  # fmt: skip
    """Write the page of the campaign stored in ``directory`` to ``out`` (default
    ``DIR/report.html``) and the flight reports of each controller's ``worst`` worst runs
    and of the runs ``replay`` into ``runs/`` beside it, all together atomically (module
    docs). ``log`` is told of each replay."""
    from ..sim.flight import simulate

    say = log or (lambda _m: None)
    stored = read_campaign(directory)
    campaign = stored.campaign
    path = Path(out) if out is not None else stored.directory / HTML_NAME
    wanted = _replays(stored, worst, replay)
    models = structure = None
    if wanted:
        store = Store.read(stored.directory)
        try:
            models, structure = store.load_models(), store.load_models(STRUCTURE)
        finally:
            store.close()
    flights: dict[tuple[int, str], FlightLink] = {}
    back = os.path.relpath(path, path.parent / RUNS_DIR)

    def flight(run_id: int, controller: str, f: IO[bytes]) -> None:
        # Flown while its file is written, so that one flight at a time is in memory; the
        # page comes last and links what was written.
        say(f"replaying run {run_id} with {controller}")
        rep = replay_run(campaign, stored.records[run_id], controller, models, structure)
        nominal = None if controller == "nominal" else simulate(rep.result.scenario.disturbance_free())
        f.write(_flight_page(rep, nominal, campaign, back).encode("utf-8"))
        url = f"{RUNS_DIR}/{flight_report_name(run_id, controller)}"
        flights[(run_id, controller)] = FlightLink(run_id, controller, url, tuple(rep.differences()))

    def page(f: IO[bytes]) -> None:
        text = campaign_report_html(stored.table, campaign, flights=flights, worst=worst, source=os.fspath(stored.directory))
        f.write(text.encode("utf-8"))

    files: list[tuple[str | os.PathLike[str], Callable[[IO[bytes]], None]]] = [
        (path.parent / RUNS_DIR / flight_report_name(k, c), partial(flight, k, c)) for k, c in wanted
    ]
    files.append((path, page))
    atomic_write_all(files, "--html")
    return HtmlReport(path, flights)
