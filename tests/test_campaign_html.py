"""A campaign's HTML report (issue 21, ``uamgpr campaign report DIR --html``): its tables
are the Markdown report's numbers and numpy's; its ECDFs are numpy's sorted values; it
loads nothing from the network; its click-through files are flight reports of the runs
flown again, whose histories give the stored metrics; in headless Chromium with every
network name unresolvable the page and a flight report load with no console error, the
plots render and the hover names the run; a missing, empty or corrupt store is a clear
error and nothing is written; a failure while writing leaves no file."""

from __future__ import annotations

import base64
import gzip
import html
import json
import re
import shutil
import sqlite3
import subprocess
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import uamgpr
from uamgpr import ParameterError
from uamgpr.campaign import Campaign, Store, load_table, metric_columns
from uamgpr.cli import main
from uamgpr.learn.controllers import CAMPAIGN_CONTROLLERS, controller_colour

pytest.importorskip("bokeh")
import uamgpr.sim.report_html  # noqa: E402
from uamgpr.campaign import report_html as R  # noqa: E402
from uamgpr.campaign.report import RATIO_FLOOR_DEG, _fmt, paired, report_markdown, statistics, worst_runs  # noqa: E402

SPEC = """\
name = "html-test"
description = "Sensor-noise case, 1.5 s, dispersed"
runs = 6
seed = 3
scenario = "base.toml"
controllers = ["baseline", "observer", "indi"]

[report]
metric = "roll.peak_error_deg"

[[dispersions]]
path = "disturbance.inertia_error"
dist = "uniform"
low = -0.3
high = 0.3

[[dispersions]]
path = "disturbance.rate[0]"
dist = "normal"
mean = 0.873
std = 0.1

[[dispersions]]
path = "steps[0].roll"
dist = "truncnormal"
mean = 0.1745
std = 0.05
low = 0.0873
high = 0.2618

[[dispersions]]
path = "allocation"
dist = "choice"
values = ["saturation_aware", "pseudo_inverse"]

[[dispersions]]
path = "sensors.seed"
dist = "seed"
"""
WORST = 2  # flight reports of each controller's worst runs


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tiny campaign flown into a store (6 runs of 1.5 s, three controllers)."""
    d = tmp_path_factory.mktemp("html-campaign")
    uamgpr.scenarios.get("sensor_noise").with_(duration=1.5).save_toml(d / "base.toml")
    (d / "spec.toml").write_text(SPEC)
    Campaign.from_toml(d / "spec.toml").run(d / "mc")
    return d / "mc"


@pytest.fixture(scope="module")
def report(store: Path) -> Path:
    """The HTML report written by the command line, its default path."""
    assert main(["campaign", "report", str(store), "--html", "--worst", str(WORST)]) == 0
    return store / "report.html"


# ---------------------------------------------------------------------- reading the page


class _Page(HTMLParser):
    """Tables (class → rows of cells (text, attributes)), every tag's attributes, scripts."""

    def __init__(self, text: str) -> None:
        super().__init__(convert_charrefs=True)
        self.tables: list[tuple[dict[str, str | None], list[tuple[dict[str, str | None], list[tuple[str, dict[str, str | None]]]]]]] = []
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.scripts: list[tuple[dict[str, str | None], str]] = []
        self._cell: list[str] | None = None
        self._script: list[str] | None = None
        self.feed(text)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        self.tags.append((tag, a))
        if tag == "table":
            self.tables.append((a, []))
        elif tag == "tr" and self.tables:
            self.tables[-1][1].append((a, []))
        elif tag in ("td", "th") and self.tables:
            self._cell = []
            self.tables[-1][1][-1][1].append(("", a))
        elif tag == "script":
            self._script = []
            self.scripts.append((a, ""))

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None:
            row = self.tables[-1][1][-1][1]
            row[-1] = ("".join(self._cell).strip(), row[-1][1])
            self._cell = None
        elif tag == "script" and self._script is not None:
            self.scripts[-1] = (self.scripts[-1][0], "".join(self._script))
            self._script = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)
        if self._script is not None:
            self._script.append(data)

    def table(self, cls: str, **attrs: str) -> list[tuple[dict[str, str | None], list[tuple[str, dict[str, str | None]]]]]:
        """The rows but the header of the first table of class ``cls`` with ``attrs``."""
        for a, rows in self.tables:
            if a.get("class") == cls and all(a.get(k.replace("_", "-")) == v for k, v in attrs.items()):
                return rows[1:]
        raise AssertionError(f"no table {cls} {attrs}")


def _models(page: str) -> dict[str, dict[str, Any]]:
    """Every bokeh model of the page's document, by id."""
    m = re.search(r'<script type="application/json" id="[^"]+">\s*(.*?)\s*</script>', page, re.S)
    assert m is not None
    doc = json.loads(html.unescape(m.group(1)))
    found: dict[str, dict[str, Any]] = {}

    def walk(x: Any) -> None:
        if isinstance(x, dict):
            if x.get("type") == "object" and "id" in x and "name" in x:
                found.setdefault(x["id"], x)
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)

    walk(doc)
    return found


def _decode(v: Any) -> Any:
    """A column of a ColumnDataSource as numpy (bokeh's base64, gzipped, little-endian arrays)."""
    if isinstance(v, dict) and v.get("type") == "ndarray":
        a = v["array"]
        if isinstance(a, dict) and a.get("type") == "bytes":
            raw = base64.b64decode(a["data"])
            if raw[:2] == b"\x1f\x8b":
                raw = gzip.decompress(raw)
            return np.frombuffer(raw, dtype=np.dtype(v["dtype"]).newbyteorder("<")).reshape(v["shape"])
        return np.array(a, dtype=v["dtype"])
    return v


def _resolve(models: dict[str, dict[str, Any]], x: Any) -> dict[str, Any]:
    return models[x["id"]]


def _sources(page: str) -> dict[str, dict[str, Any]]:
    """Named ColumnDataSources: name → column → values."""
    out = {}
    for m in _models(page).values():
        attrs = m.get("attributes", {})
        if m["name"] == "ColumnDataSource" and attrs.get("name"):
            out[attrs["name"]] = {k: _decode(v) for k, v in attrs["data"]["entries"]}
    return out


def _campaign(directory: Path) -> Campaign:
    store = Store.read(directory)
    try:
        return store.campaign()
    finally:
        store.close()


def _column(table: Any, controller: str, col: str) -> dict[int, float]:
    ci, ri, ki = table.columns.index("controller"), table.columns.index("run_id"), table.columns.index(col)
    return {r[ri]: r[ki] for r in table.rows if r[ci] == controller and r[ki] is not None}


# ---------------------------------------------------------------------- the numbers


def test_statistics_and_paired_tables_are_the_markdown_reports_numbers(store: Path, report: Path) -> None:
    table = load_table(store)
    campaign = _campaign(store)
    page = _Page(report.read_text())
    stats = statistics(table, campaign)
    markdown = report_markdown(table, campaign)
    rows = page.table("stats")
    assert len(rows) == sum(len(per) for per in stats.values())
    for attrs, cells in rows:
        col, c = attrs["data-metric"], attrs["data-controller"]
        assert col is not None and c is not None
        s = stats[c][col]
        numbers = cells[-8:]  # n, failed, mean, std, p50, p95, p99, max
        assert [t for t, _ in numbers[:2]] == [str(int(s["n"])), str(int(s["failed"]))]
        for (text, a), key in zip(numbers[2:], ("mean", "std", "p50", "p95", "p99", "max")):
            assert float(a["data-value"] or "nan") == s[key] and text == _fmt(s[key])
        # The Markdown report's row of the same controller and metric, cell for cell.
        section = markdown.split(f"### {c}\n")[1]
        md = next(line for line in section.splitlines() if line.startswith(f"| {col} |"))
        assert [x.strip() for x in md.strip("|").split("|")] == [col, numbers[0][0], *(t for t, _ in numbers[2:])]
        # Independently, numpy on the raw table.
        v = np.array(list(_column(table, c, col).values()))
        assert s["mean"] == pytest.approx(v.mean(), rel=1e-12, abs=1e-300)
        assert s["p50"] == pytest.approx(np.median(v), rel=1e-12, abs=1e-300)
        assert s["std"] == pytest.approx(v.std(ddof=1), rel=1e-9, abs=1e-300)
        assert s["p95"] == pytest.approx(np.percentile(v, 95), rel=1e-12, abs=1e-300)
        assert s["p99"] == pytest.approx(np.percentile(v, 99), rel=1e-12, abs=1e-300)
        assert s["max"] == v.max()
    pairs = paired(table, campaign)
    prow = page.table("paired")
    assert len(prow) == len(pairs)
    for (_, cells), p in zip(prow, pairs):
        assert [t for t, _ in cells[:4]] == [p["a"], p["b"], p["metric"], str(p["n"])]
        assert float(cells[4][1]["data-value"] or "nan") == p["win_rate"] and cells[4][0] == f"{p['win_rate']:.3f}"
        assert float(cells[5][1]["data-value"] or "nan") == p["median_ratio"]
        assert f"| {p['a']} | {p['b']} | {p['metric']} | {p['n']} | {cells[4][0]} | {cells[5][0]} | {cells[6][0]} |" in markdown
        a, b = _column(table, p["a"], p["metric"]), _column(table, p["b"], p["metric"])
        x, y = np.array([a[k] for k in sorted(a)]), np.array([b[k] for k in sorted(a)])
        ratio = np.maximum(x, RATIO_FLOOR_DEG) / np.maximum(y, RATIO_FLOOR_DEG)
        assert p["median_ratio"] == pytest.approx(np.median(ratio), rel=1e-12)
        assert p["win_rate"] == pytest.approx(np.mean(x < y) + 0.5 * np.mean(x == y))


def test_the_ecdfs_and_points_are_the_tables_values(store: Path, report: Path) -> None:
    table = load_table(store)
    campaign = _campaign(store)
    sources = _sources(report.read_text())
    metrics = [c for c in metric_columns() if c in table.columns]
    checked = 0
    for c in campaign.controllers:
        plain, linked = sources[f"runs:{c}"], sources[f"flights:{c}"]
        runs = np.concatenate([plain["run"], linked["run"]])
        assert sorted(runs.tolist()) == sorted(_column(table, c, "run_id"))
        assert len(linked["run"]) == WORST  # the worst runs replayed, linked
        for i, col in enumerate(metrics):
            values = _column(table, c, col)
            if not values:
                assert f"ecdf:{c}:{col}" not in sources
                continue
            line = sources[f"ecdf:{c}:{col}"]
            want = np.sort(np.array(list(values.values())))
            np.testing.assert_array_equal(line["x"], want)
            np.testing.assert_array_equal(line["y"], np.arange(1, len(want) + 1) / len(want))
            # Each run's point: its value, and its fraction of the runs at or below it.
            got = dict(zip(runs.tolist(), np.concatenate([plain[f"m{i}"], linked[f"m{i}"]]).tolist()))
            frac = dict(zip(runs.tolist(), np.concatenate([plain[f"e{i}"], linked[f"e{i}"]]).tolist()))
            for k, v in values.items():
                assert got[k] == v
                assert frac[k] == pytest.approx(np.count_nonzero(want <= v) / len(want), abs=1e-6)
            checked += 1
    assert checked > 40


def test_ecdf_of_ties_and_missing_values() -> None:
    xs, ys, each = R.ecdf([1.0, None, 0.0, 1.0])
    np.testing.assert_array_equal(xs, [0.0, 1.0, 1.0])
    np.testing.assert_array_equal(ys, [1 / 3, 2 / 3, 1.0])
    np.testing.assert_array_equal(each, [1.0, np.nan, 1 / 3, 1.0])  # a tie is at the top of its step


def test_units_labels_and_colours() -> None:
    assert R.parameter_unit("steps[0].roll") == "rad"
    assert R.parameter_unit("disturbance.rate[1]") == "rad/s²"
    assert R.parameter_unit("vehicle.mass") == "kg" and R.parameter_unit("vehicle.inertia[2]") == "kg·m²"
    assert R.parameter_unit("gusts[0].amplitude[1]") == "m/s" and R.parameter_unit("events[0].time") == "s"
    assert R.parameter_unit("sensors.gyro_noise_density") == "deg/s/√Hz" and R.parameter_unit("wind.north") == "m/s"
    assert R.parameter_unit("disturbance.inertia_error") == "" and R.parameter_unit("allocation") == ""
    assert set(R.METRIC_LABELS) == set(uamgpr.campaign.METRICS)  # every metric has its words and unit
    assert R.metric_label("pitch.rmse_vs_command_deg") == ("pitch RMSE vs command", "deg")
    # Each its own colour (the registry's, as in every figure) and marker.
    assert len({R.controller_style(c)[0] for c in CAMPAIGN_CONTROLLERS}) == len(CAMPAIGN_CONTROLLERS)
    assert len({R.controller_style(c)[1] for c in CAMPAIGN_CONTROLLERS}) == len(CAMPAIGN_CONTROLLERS)
    assert all(R.controller_style(c)[0] == controller_colour(c) for c in CAMPAIGN_CONTROLLERS)


# ---------------------------------------------------------------------- self-contained


def _no_external_reference(text: str) -> None:
    page = _Page(text)
    for tag, attrs in page.tags:
        for key in ("src", "href", "data", "action", "poster"):
            v = (attrs.get(key) or "").strip().lower()
            assert not v.startswith(("http:", "https:", "//", "ftp:")), (tag, key, v)
        assert tag not in ("link", "iframe", "img", "embed", "object"), tag  # nothing to fetch
    assert page.scripts and all("src" not in a for a, _ in page.scripts)  # JavaScript inline
    assert sum(len(s) for _, s in page.scripts) > 500_000  # bokeh itself is in the page
    assert not re.search(r"url\(\s*['\"]?(https?:)?//", text)  # no CSS import or font from elsewhere
    assert not re.search(r"@import", text)


def test_the_page_and_its_flight_reports_are_self_contained(report: Path) -> None:
    _no_external_reference(report.read_text())
    flights = sorted((report.parent / "runs").glob("*.html"))
    assert flights
    _no_external_reference(flights[0].read_text())


# ---------------------------------------------------------------------- click-through


def _figure_lines(page: str, title: str) -> dict[str, dict[str, Any]]:
    """The lines of the figure titled ``title``: line colour → its data."""
    models = _models(page)
    fig = next(m for m in models.values() if m["name"] == "Figure"
               and _resolve(models, m["attributes"]["title"])["attributes"].get("text") == title)  # fmt: skip
    out = {}
    for ref in fig["attributes"]["renderers"]:
        r = _resolve(models, ref)
        glyph = _resolve(models, r["attributes"]["glyph"])
        if glyph["name"] == "Line":
            src = _resolve(models, r["attributes"]["data_source"])
            out[glyph["attributes"]["line_color"]] = {k: _decode(v) for k, v in src["attributes"]["data"]["entries"]}
    return out


def test_click_through_to_flight_reports_of_the_replayed_runs(store: Path, report: Path) -> None:
    table = load_table(store)
    campaign = _campaign(store)
    text = report.read_text()
    page = _Page(text)
    models = _models(text)
    # Taps on the ringed points open @url: the flight reports' sources carry them.
    taps = [m for m in models.values() if m["name"] == "TapTool"]
    assert taps and all(_resolve(models, t["attributes"]["callback"])["attributes"]["url"] == "@url" for t in taps)
    sources = _sources(text)
    linked = {(int(k), c) for c in campaign.controllers for k, u in zip(sources[f"flights:{c}"]["run"], sources[f"flights:{c}"]["url"])
              if u == f"runs/{k}_{c}.html"}  # fmt: skip
    # The worst runs of each controller, linked from the worst-runs tables too.
    for c in campaign.controllers:
        worst = [int(r[0]) for r in worst_runs(table, campaign, c, WORST)]
        assert {k for k, cc in linked if cc == c} == set(worst)
        rows = page.table("worst", data_controller=c)
        assert [int(cells[0][0]) for _, cells in rows[:WORST]] == worst
        assert all(cells[-2][0] == "open" for _, cells in rows[:WORST]) and all("not replayed" in cells[-2][0] for _, cells in rows[WORST:])
    hrefs = {a["href"] for tag, a in page.tags if tag == "a" and (a.get("href") or "").startswith("runs/")}
    assert hrefs == {f"runs/{k}_{c}.html" for k, c in linked}
    assert sorted(p.name for p in (report.parent / "runs").iterdir()) == sorted(h.split("/")[1] for h in hrefs)
    # Each is a flight report of the run flown again: its histories give the stored metrics.
    ri, ci = table.columns.index("run_id"), table.columns.index("controller")
    for k, c in sorted(linked):
        flight = (report.parent / f"runs/{k}_{c}.html").read_text()
        for title in ("roll: attitude and command", "body rates and rate command", "throttle commands (saturation at 0 and 1 marked)",
                      "measured gyro: power spectral density"):  # fmt: skip
            assert title in flight
        assert f"run {k} flown again with {c}" in flight and "every replayed metric is the recorded one, bit for bit" in flight
        assert "href='../report.html'" in flight
        row = dict(zip(table.columns, next(r for r in table.rows if r[ri] == k and r[ci] == c)))
        for i, axis in enumerate(("roll", "pitch", "yaw")):
            lines = _figure_lines(flight, f"{axis}: attitude and command")
            t = lines["#000000"]["x"]
            attitude = lines[uamgpr.sim.report_html.COLOURS[i]]["y"]
            err = attitude - lines["#000000"]["y"]
            assert np.sqrt(np.mean(err**2)) == pytest.approx(row[f"{axis}.rmse_vs_command_deg"], rel=1e-9)
            assert np.abs(err[t >= 1.0]).max() == pytest.approx(row[f"{axis}.peak_error_deg"], rel=1e-9)
            free = lines["#bbbbbb"]["y"]
            assert np.sqrt(np.mean((attitude - free) ** 2)) == pytest.approx(row[f"{axis}.rmse_vs_disturbance_free_deg"], rel=1e-9)
    # The list of flight reports says each replay is the record.
    assert all(cells[-1][0] == "identical to the record" for _, cells in page.table("flights"))


def test_named_runs_and_a_replay_that_differs(store: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--replay names a run; a record whose metric the replay does not give is flagged on
    the page and in the exit status."""
    d = tmp_path / "mc"
    shutil.copytree(store, d)
    conn = sqlite3.connect(d / "campaign.sqlite")
    res = json.loads(conn.execute("SELECT results FROM runs WHERE run_id = 4").fetchone()[0])
    res["observer"]["metrics"]["pitch"]["control_effort_nm"] += 1e-9
    conn.execute("UPDATE runs SET results = ? WHERE run_id = 4", (json.dumps(res),))
    conn.commit()
    conn.close()
    out = tmp_path / "page" / "campaign.html"
    assert main(["campaign", "report", str(d), "--html", str(out), "--worst", "0", "--replay", "4"]) == 1
    err = capsys.readouterr().err
    assert "the replayed metrics differ from the record: run 4 with observer (pitch.control_effort_nm)" in err
    assert sorted(p.name for p in (out.parent / "runs").iterdir()) == ["4_baseline.html", "4_indi.html", "4_observer.html"]
    page = _Page(out.read_text())
    checks = {cells[1][0]: cells[-1][0] for _, cells in page.table("flights")}
    assert checks["observer"] == "differs from the record: pitch.control_effort_nm" and checks["baseline"] == "identical to the record"
    assert "the replayed metrics differ from the record: pitch.control_effort_nm" in (out.parent / "runs/4_observer.html").read_text()


def test_failed_runs_are_listed_first_and_not_replayed(tmp_path: Path) -> None:
    spec = ('runs = 8\nseed = 1\nscenario = "base.toml"\ncontrollers = ["baseline", "observer"]\n'
            '[[dispersions]]\npath = "disturbance.inertia_error"\ndist = "normal"\nmean = -0.6\nstd = 0.4\n')  # fmt: skip
    uamgpr.scenarios.get("case1").with_(duration=1.2).save_toml(tmp_path / "base.toml")
    (tmp_path / "s.toml").write_text(spec)
    table = Campaign.from_toml(tmp_path / "s.toml").run(tmp_path / "mc")
    failed = sorted({r[0] for r in table.rows if r[3] != "ok"})
    assert failed and len(failed) < 8
    written = R.write_html_report(tmp_path / "mc", worst=len(failed) + 1)
    assert {k for k, _ in written.flights} & set(failed) == set()  # a failed record has no flight
    page = _Page(written.path.read_text())
    for c in ("baseline", "observer"):
        rows = page.table("worst", data_controller=c)
        assert [int(cells[0][0]) for _, cells in rows[: len(failed)]] == failed
        assert all(cells[-2][0] == "– (failed: no flight)" and "disturbance.inertia_error" in cells[-1][0]
                   for _, cells in rows[: len(failed)])  # fmt: skip
        assert rows[len(failed)][1][-2][0] == "open"
    assert {cells[-7][0] for attrs, cells in page.table("stats")} == {str(len(failed))}  # the failed column


# ---------------------------------------------------------------------- headless Chromium

_PROBE = """<script>
window.addEventListener("load", () => setTimeout(() => {
  try {
    const plots = [...Bokeh.index.all_views()].filter(v => v.model && v.model.type == "Figure");
    const pv = plots.find(p => p.model.title.text.includes(" against "));
    const r = pv.model.renderers.find(r => r.data_source && (r.data_source.name || "").startsWith("flights:"));
    const d = r.data_source.data;
    const sx = pv.frame.x_scale.compute(d[r.glyph.x.field][0]), sy = pv.frame.y_scale.compute(d[r.glyph.y.field][0]);
    const el = pv.canvas_view.events_el, box = el.getBoundingClientRect();
    const at = {clientX: box.left + sx, clientY: box.top + sy, bubbles: true, pointerType: "mouse", isPrimary: true, pointerId: 1};
    for (const kind of ["pointerover", "pointerenter", "pointermove"]) el.dispatchEvent(new PointerEvent(kind, at));
    setTimeout(() => {
      const rows = [];
      const walk = (root) => root.querySelectorAll("*").forEach(e => {
        if (e.shadowRoot) walk(e.shadowRoot);
        if ((e.className || "").toString() == "bk-tooltip-content") rows.push(e.innerText.replace(/\\n/g, " | "));
      });
      walk(document);
      console.log("PROBE tooltip: " + rows.join(" || "));
    }, 500);
  } catch (e) { console.log("PROBE failed: " + e); }
}, 1500));
</script>
"""


def _chromium(page: Path, shot: Path, height: int = 2400) -> str:
    proc = subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", f"--window-size=1400,{height}",
         "--virtual-time-budget=10000", "--enable-logging=stderr", "--v=0",
         "--host-resolver-rules=MAP * ~NOTFOUND",  # no network name resolves: a request would fail, and say so
         f"--screenshot={shot}", page.as_uri()],
        capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    log = proc.stderr
    assert proc.returncode == 0, log[-2000:]
    assert "document idle" in log  # bokeh rendered the document
    for bad in ("ERROR:CONSOLE", "Uncaught", "ERR_NAME_NOT_RESOLVED", "Failed to load resource", "[bokeh] Error", "PROBE failed"):
        assert bad not in log, (bad, log[-3000:])
    return log


@pytest.mark.skipif(shutil.which("chromium") is None, reason="needs Debian's chromium (tests/check.sh installs it under CI)")
def test_the_report_loads_offline_in_headless_chromium(report: Path, tmp_path: Path) -> None:
    import matplotlib.image

    # The page with its tables hidden (so that a colour on the screen is a plot's) and a
    # hover: it loads, the plots drew each controller in its colour, and hovering a ringed
    # point of a scatter names the run, its values with units and its flight report.
    probe = report.parent / "probe.html"
    text = report.read_text()
    at = text.rindex("</body>")
    probe.write_text(text[:at] + "<style>table, .sw { visibility: hidden; }</style>" + _PROBE + text[at:])
    try:
        log = _chromium(probe, tmp_path / "probe.png")
    finally:
        probe.unlink()
    image = np.asarray(matplotlib.image.imread(tmp_path / "probe.png"))[..., :3]
    assert image.std() > 0.05 and (image.mean(axis=2) < 0.6).mean() > 0.005  # lines and text, not a blank page
    for c in ("baseline", "observer", "indi"):
        rgb = np.array([int(R.controller_style(c)[0][k : k + 2], 16) for k in (1, 3, 5)]) / 255.0
        assert (np.abs(image - rgb).max(axis=2) < 0.03).sum() > 300, c
    tip = next(line for line in log.splitlines() if "PROBE tooltip:" in line)
    for part in ("run:", "controller:", "roll.peak_error_deg:", " deg", "disturbance.rate[0]:", "rad/s² (", "deg/s²)",
                 "steps[0].roll:", "allocation:", "sensors.seed:", "flight report:", "click the point to open it"):  # fmt: skip
        assert part in tip, (part, tip)
    # A flight report it links to loads too.
    flight = sorted((report.parent / "runs").glob("*.html"))[0]
    _chromium(flight, tmp_path / "flight.png", 1400)
    image = np.asarray(matplotlib.image.imread(tmp_path / "flight.png"))[..., :3]
    assert image.std() > 0.05 and (image.mean(axis=2) < 0.6).mean() > 0.005


# ---------------------------------------------------------------------- bad input, atomicity


def _corrupt(store: Path, tmp_path: Path, sql: str, *args: Any) -> Path:
    d = tmp_path / "bad"
    shutil.copytree(store, d, ignore=shutil.ignore_patterns("report.html", "runs"))
    conn = sqlite3.connect(d / "campaign.sqlite")
    conn.execute(sql, args)
    conn.commit()
    conn.close()
    return d


def _refused(d: Path, capsys: pytest.CaptureFixture[str], *parts: str) -> None:
    capsys.readouterr()
    assert main(["campaign", "report", str(d), "--html"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uamgpr: error: ") and err.count("\n") == 1, err
    for part in parts:
        assert part in err, (part, err)
    if d.is_dir():
        assert not (d / "report.html").exists() and not (d / "runs").exists()
        assert not [p for p in d.iterdir() if p.name.endswith(".tmp")]


def test_a_missing_empty_or_corrupt_store_is_named_and_nothing_written(store: Path, tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    _refused(tmp_path / "nowhere", capsys, "DIR", "does not exist")
    (tmp_path / "empty").mkdir()
    _refused(tmp_path / "empty", capsys, "DIR", "holds no campaign (campaign.sqlite is missing)")
    # A store created, no run finished yet.
    Store.open(tmp_path / "new", Campaign.from_toml((store.parent / "spec.toml").read_text().replace('"base.toml"', '"sensor_noise"'))).close()
    _refused(tmp_path / "new", capsys, "DIR", "holds no finished run yet")
    # Half-written run records: the run and the field named.
    d = _corrupt(store, tmp_path, "UPDATE runs SET results = substr(results, 1, 50) WHERE run_id = 3")
    _refused(d, capsys, "run 3 results (", "campaign.sqlite) is not valid JSON", "half-written or corrupt record", "DELETE FROM runs WHERE run_id = 3")
    shutil.rmtree(d)
    d = _corrupt(store, tmp_path, "UPDATE runs SET results = json_remove(results, '$.observer.metrics.pitch') WHERE run_id = 2")
    _refused(d, capsys, "run 2 results.observer.metrics.pitch (", "is missing")
    shutil.rmtree(d)
    d = _corrupt(store, tmp_path, "UPDATE runs SET results = json_set(results, '$.indi.metrics.roll.peak_error_deg', 'x') WHERE run_id = 1")
    _refused(d, capsys, "run 1 results.indi.metrics.roll.peak_error_deg (", "is 'x', not a finite number")
    shutil.rmtree(d)
    d = _corrupt(store, tmp_path, "UPDATE runs SET dispersed = json_remove(dispersed, '$.\"steps[0].roll\"') WHERE run_id = 5")
    _refused(d, capsys, "run 5 dispersed['steps[0].roll'] (", "is missing")
    shutil.rmtree(d)
    d = _corrupt(store, tmp_path, "UPDATE runs SET results = json_remove(results, '$.indi') WHERE run_id = 0")
    _refused(d, capsys, "run 0 results.indi (", "is missing")
    shutil.rmtree(d)
    d = _corrupt(store, tmp_path, "DELETE FROM meta WHERE key = 'spec'")
    _refused(d, capsys, "meta.spec (", "is missing: a half-created store")
    shutil.rmtree(d)
    # Not a store at all.
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "campaign.sqlite").write_bytes(b"not an SQLite file " * 200)
    _refused(tmp_path / "junk", capsys, "campaign.sqlite is not a readable campaign store", "file is not a database")
    (tmp_path / "junk" / "campaign.sqlite").write_bytes(b"")
    _refused(tmp_path / "junk", capsys, "holds no campaign tables")
    # From Python: the same errors.
    with pytest.raises(ParameterError) as e:
        R.read_campaign(tmp_path / "new")
    assert e.value.field == "DIR"


def test_usage(store: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for args, part in ((["--worst", "3"], "--worst applies to the HTML report: add --html"),
                       (["--replay", "1"], "--replay applies to the HTML report"),
                       (["--html", str(tmp_path / "r.txt")], "--html must end in .html"),
                       (["--html", "--replay", "99"], "--replay run 99 is not stored in"),
                       (["--html", "--out", str(tmp_path / "r")], "--out is the Markdown report's directory"),
                       (["--html", str(tmp_path)], "--html must end in .html"),
                       (["--html", "--worst", "-1"], "--worst: must be >= 0")):  # fmt: skip
        capsys.readouterr()
        assert main(["campaign", "report", str(store), *args]) == 2, args
        assert part in capsys.readouterr().err, args
    assert not list(tmp_path.iterdir())
    # Without --html the Markdown report is as it was (and no HTML).
    assert main(["campaign", "report", str(store), "--out", str(tmp_path / "md")]) == 0
    assert sorted(p.suffix for p in (tmp_path / "md").iterdir()) == [".md", ".png", ".png", ".png", ".png", ".png", ".png", ".png",
                                                                     ".png", ".png", ".png"]  # fmt: skip


def test_a_failure_while_writing_leaves_every_file_as_it_was(store: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                            capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    d = tmp_path / "mc"
    shutil.copytree(store, d, ignore=shutil.ignore_patterns("report.html", "runs"))
    real = uamgpr.sim.report_html.flight_report_html
    calls = {"n": 0}

    def second_fails(*args: Any, **kwargs: Any) -> str:
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(28, "No space left on device")
        return real(*args, **kwargs)

    monkeypatch.setattr(uamgpr.sim.report_html, "flight_report_html", second_fails)
    with pytest.raises(OSError):
        R.write_html_report(d, worst=1)
    assert calls["n"] == 2 and not (d / "report.html").exists()
    assert not (d / "runs").exists() or not list((d / "runs").iterdir())  # no flight report, no temporary
    assert not [p for p in d.rglob("*") if p.name.endswith(".tmp")]
    # A report written before stays whole when writing the next one fails (the command
    # line's status 1, one line).
    monkeypatch.setattr(uamgpr.sim.report_html, "flight_report_html", real)
    first = R.write_html_report(d, worst=1)
    before = {p: p.read_bytes() for p in [first.path, *(d / "runs").iterdir()]}
    calls["n"] = 0
    monkeypatch.setattr(uamgpr.sim.report_html, "flight_report_html", second_fails)
    assert main(["campaign", "report", str(d), "--html", "--worst", "2"]) == 1
    assert "uamgpr: error: cannot write or read: No space left on device" in capsys.readouterr().err
    assert {p: p.read_bytes() for p in [first.path, *(d / "runs").iterdir()]} == before
    assert not [p for p in d.rglob("*") if p.name.endswith(".tmp")]
