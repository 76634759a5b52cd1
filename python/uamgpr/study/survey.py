"""The survey (issue 18, ``uamgpr study --out DIR``): every named scenario flown with every
controller over seeds, with the sensors on, against the disturbance-free flight.

One job is a scenario at a seed:

* the scenario gets the ADIS16470 gyro and attitude noise and a one-step delay
  (``Sensors.adis16470(seed=seed, delay_steps=1)``) unless it has sensors of its own;
* the GPs are trained as :func:`uamgpr.study.reproduce.run_case` trains them (same seed);
* every controller of :data:`SURVEY_CONTROLLERS` flies it. ``observer_tuned`` and
  ``indi_tuned`` are the observer and INDI at the gain and cutoff of the sweep of
  :mod:`uamgpr.study.classical` with the lowest tilt RMSE within the activity budget
  (:data:`~uamgpr.study.classical.ACTIVITY_BUDGET` × ``observer_fast``'s throttle-rate
  RMS); the better of the two is the *best classical* controller;
* each flight gives its tilt RMSE against the disturbance-free flight (deg, roll and pitch
  in quadrature: :func:`~uamgpr.study.classical.tilt_rmse`) and its yaw RMSE, its peak roll
  or pitch error after the first second of each step (deg), its throttle-rate RMS (1/s),
  the gap it closes between the best classical controller and ``truth`` on the tilt RMSE
  (:func:`~uamgpr.study.classical.gap_closed`), and whether it lost the vehicle: roll or
  pitch beyond :data:`LOSS_ATTITUDE_DEG`, or a flight the core stopped (divergence, the
  Euler singularity).

Each job's result is written atomically to ``DIR/runs/<scenario>-seed<k>.json`` as soon as
it is done; a study that is stopped (even by SIGKILL) and started again flies only the jobs
without a file, and, every job being seeded, ends with the files a study run at once
writes. Then :func:`summarise` writes ``table.md`` and ``survey.json`` (median and worst over
the seeds per scenario and controller), a figure per scenario
(``DIR/figures/<scenario>.png``) and ``README.md``.
"""

from __future__ import annotations

import json
import math
import os
import statistics
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import IO, Any

import numpy as np

from .._io import atomic_write, check_output_dir
from ..errors import DivergenceError, ParameterError, SingularityError
from ..learn.controllers import ESTIMATING, controller_colour, controller_flight
from ..sim import scenarios
from ..sim.conditions import Sensors
from ..sim.flight import SimulationResult, simulate
from ..sim.scenario import Scenario
from ..validation import seed as check_seed
from .classical import ACTIVITY_BUDGET, Setting, best, flight_figures, gap_closed, sweep
from .reproduce import case_models

__all__ = [
    "LOSS_ATTITUDE_DEG",
    "SURVEY_CONTROLLERS",
    "job_name",
    "run_job",
    "study",
    "summarise",
    "survey_scenario",
]

#: The controllers of the survey, in the order of its tables.
SURVEY_CONTROLLERS = (
    "baseline", "observer", "observer_fast", "observer_tuned", "indi", "indi_tuned", "gpr", "hybrid", "hybrid_indi",
    "online", "truth",
)  # fmt: skip
#: A flight whose roll or pitch passes this (deg) has lost the vehicle.
LOSS_ATTITUDE_DEG = 60.0
_TUNED = {"observer_tuned": "observer", "indi_tuned": "indi"}


def survey_scenario(name: str, seed: int) -> Scenario:
    """Named scenario ``name`` as the survey flies it at ``seed``: with the ADIS16470 sensors
    and a one-step delay unless it has sensors of its own."""
    sc = scenarios.get(name)
    if sc.sensors is None:
        sc = sc.with_(sensors=Sensors.adis16470(seed=seed, delay_steps=1))
    return sc


def job_name(scenario: str, seed: int) -> str:
    """The file name of a job's result."""
    return f"{scenario}-seed{seed}.json"


def _lost(result: SimulationResult) -> str | None:
    tilt = np.degrees(np.abs(result.euler[:, :2])).max(axis=1)
    over = np.flatnonzero(tilt > LOSS_ATTITUDE_DEG)
    return None if over.size == 0 else f"roll or pitch beyond {LOSS_ATTITUDE_DEG:g} deg at t = {result.t[over[0]]:.3f} s"


def _entry(result: SimulationResult, nominal: SimulationResult, estimates: bool) -> dict[str, Any]:
    return {**flight_figures(result, nominal, estimates), "lost": _lost(result)}


_NOT_FLOWN = {"rmse_deg": math.nan, "yaw_rmse_deg": math.nan, "peak_deg": math.nan, "activity_per_s": math.nan}


def _setting_entry(s: Setting) -> dict[str, Any]:
    return {"rmse_deg": s.rmse_deg, "yaw_rmse_deg": s.yaw_rmse_deg, "peak_deg": s.peak_deg,
            "activity_per_s": s.activity_per_s, "lost": None, "setting": s.value}  # fmt: skip


def run_job(name: str, seed: int) -> dict[str, Any]:
    """One job of the survey (see the module docs): scenario ``name`` at ``seed``."""
    check_seed("seed", seed)
    sc = survey_scenario(name, seed)
    nominal_sc, _ = controller_flight("nominal", sc)
    nominal = simulate(nominal_sc)
    _, models, structured = case_models(sc, seed=seed)
    controllers: dict[str, dict[str, Any]] = {}
    settings, base = sweep(sc)
    for c in SURVEY_CONTROLLERS:
        if c in _TUNED:
            tuned = best(settings, base, _TUNED[c])
            if tuned is None:  # not even the slowest setting within the budget
                controllers[c] = {**_NOT_FLOWN, "lost": None, "setting": None}
            else:
                controllers[c] = _setting_entry(tuned)
            continue
        fly, estimator = controller_flight(c, sc, models, structure_models=structured)
        try:
            controllers[c] = _entry(simulate(fly, estimator), nominal, c in ESTIMATING)
        except (DivergenceError, SingularityError) as e:
            controllers[c] = {**_NOT_FLOWN, "lost": str(e)}
    classical = min((controllers[c] for c in _TUNED), key=lambda e: e["rmse_deg"] if e["setting"] else math.inf)
    floor = controllers["truth"]["rmse_deg"]
    for entry in controllers.values():
        entry["gap_closed"] = gap_closed(entry["rmse_deg"], classical["rmse_deg"], floor)
    return {
        "scenario": name, "seed": seed, "sensors": "scenario's own" if scenarios.get(name).sensors else
        f"adis16470(seed={seed}, delay_steps=1)", "budget_per_s": ACTIVITY_BUDGET * base,
        "best_classical": {"kind": next(c for c in _TUNED if controllers[c] is classical), "rmse_deg": classical["rmse_deg"]},
        "controllers": controllers,
    }  # fmt: skip


def _write_text(path: Path, text: str) -> None:
    data = text.encode()

    def write(f: IO[bytes]) -> None:
        f.write(data)

    atomic_write(path, write)


def _write_json(path: Path, data: Any) -> None:
    _write_text(path, json.dumps(data, indent=1, allow_nan=True))


def _job(args: tuple[str, int, str]) -> str:
    name, seed, runs = args
    path = Path(runs) / job_name(name, seed)
    _write_json(path, run_job(name, seed))
    return path.name


def study(
    out: str | os.PathLike[str], *, names: Sequence[str] | None = None, seeds: Sequence[int] = range(10),
    workers: int = 1, figures: bool = True, progress: Callable[[str], None] = lambda _: None,
) -> dict[str, Any]:  # fmt: skip
    """Fly the survey into ``out`` (see the module docs): scenarios ``names`` (default: every
    named one) at ``seeds``, ``workers`` jobs at a time; jobs whose result file exists are
    not flown again. Then :func:`summarise`; its summary."""
    names = list(scenarios.names() if names is None else names)
    for n in names:
        scenarios.get(n)  # an unknown name fails here, before anything is flown
    seeds = [check_seed("seeds", s) for s in seeds]
    if not seeds:
        raise ParameterError("seeds", "is empty; give at least one seed")
    if not (isinstance(workers, int) and 1 <= workers <= 256):
        raise ParameterError("workers", f"must be a whole number 1..256, got {workers!r}")
    target = check_output_dir(out, ["table.md", "survey.json", "README.md"], "--out")
    runs = target / "runs"
    for d in (runs, target / "figures"):
        if d.exists() and not d.is_dir():
            raise ParameterError("--out", f"{os.fspath(d)!r} is not a directory; the study keeps its {d.name} there")
    runs.mkdir(parents=True, exist_ok=True)
    todo = [(n, s, os.fspath(runs)) for n in names for s in seeds if not (runs / job_name(n, s)).is_file()]
    progress(f"survey: {len(names)} scenarios x {len(seeds)} seeds, {len(todo)} jobs to fly "
             f"({len(names) * len(seeds) - len(todo)} already done)")  # fmt: skip
    if workers == 1:
        for k, job in enumerate(todo, 1):
            progress(f"  [{k}/{len(todo)}] {_job(job)}")
    else:
        with ProcessPoolExecutor(workers) as pool:
            for k, done in enumerate(pool.map(_job, todo), 1):
                progress(f"  [{k}/{len(todo)}] {done}")
    return summarise(target, names, seeds, figures=figures)


_COLUMNS = ("rmse_deg", "yaw_rmse_deg", "peak_deg", "activity_per_s", "gap_closed")


def _stats(values: list[float], worst: Callable[[list[float]], float]) -> tuple[float, float]:
    finite = [v for v in values if math.isfinite(v)]
    if not finite:
        return math.nan, math.nan
    return statistics.median(finite), worst(finite)


def summarise(out: str | os.PathLike[str], names: Sequence[str], seeds: Sequence[int], *,
              figures: bool = True) -> dict[str, Any]:  # fmt: skip
    """From the job files in ``out/runs``: per scenario and controller the median and the
    worst over ``seeds`` of each figure (worst: largest, but smallest for the gap closed)
    and the losses; written to ``survey.json``, ``table.md``, ``README.md`` and (if
    ``figures``) ``figures/<scenario>.png``. The summary."""
    target = Path(out)
    jobs = {}
    for n in names:
        for s in seeds:
            path = target / "runs" / job_name(n, s)
            try:
                jobs[(n, s)] = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as e:
                raise ParameterError(str(path), f"is missing or not a survey result ({e}); fly the study again") from None
    summary: dict[str, Any] = {"seeds": list(seeds), "controllers": list(SURVEY_CONTROLLERS), "scenarios": {}}
    for n in names:
        rows: dict[str, Any] = {}
        for c in SURVEY_CONTROLLERS:
            entries = [jobs[(n, s)]["controllers"][c] for s in seeds]
            row: dict[str, Any] = {"losses": sum(e["lost"] is not None for e in entries)}
            for col in _COLUMNS:
                worst = min if col == "gap_closed" else max
                row[col] = _stats([float(e[col]) for e in entries], worst)
            settings = sorted({e["setting"] for e in entries if e.get("setting") is not None})
            if settings:
                row["settings"] = settings
            rows[c] = row
        summary["scenarios"][n] = rows
    _write_json(target / "survey.json", summary)
    table = table_markdown(summary)
    _write_text(target / "table.md", table)
    readme = _readme(summary, table)
    _write_text(target / "README.md", readme)
    if figures:
        for n in names:
            _figure(target / "figures" / f"{n}.png", n, [jobs[(n, s)] for s in seeds])
    return summary


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return "–"
    return f"{x:.3g}" if x == 0.0 or abs(x) >= 0.001 else f"{x:.1e}"


def table_markdown(summary: dict[str, Any]) -> str:
    """The survey's table, one section per scenario: median / worst over the seeds."""
    seeds = summary["seeds"]
    lines = [
        f"Median / worst over seeds {', '.join(map(str, seeds))}. Tilt RMSE: roll and pitch against the "
        "disturbance-free flight, in quadrature (deg); yaw RMSE beside it. Peak: roll or pitch error after the "
        "first second of each step (deg). Activity: RMS of the throttle rate (1/s). Gap closed, on the tilt "
        "RMSE: (best classical − it) / (best classical − truth), 1 at truth, 0 at the best classical, "
        "negative when worse; worst is the smallest; – where truth is not below the best classical. Losses: "
        f"flights beyond {LOSS_ATTITUDE_DEG:g} deg of roll or pitch or stopped by the core (their figures are "
        "left out of the median and worst).",
        "",
    ]
    for n, rows in summary["scenarios"].items():
        lines += [f"## {n}", "",
                  "| controller | tilt RMSE (deg) | yaw RMSE (deg) | peak (deg) | activity (1/s) | gap closed | losses |",
                  "|---|---|---|---|---|---|---|"]  # fmt: skip
        for c, row in rows.items():
            label = c + (f" ({', '.join(f'{v:g}' for v in row['settings'])})" if "settings" in row else "")
            cells = [" / ".join(_fmt(v) for v in row[col]) for col in _COLUMNS]
            lines.append(f"| {label} | " + " | ".join(cells) + f" | {row['losses']}/{len(seeds)} |")
        lines.append("")
    return "\n".join(lines)


def _version() -> str:
    from .. import __version__

    return __version__


def _readme(summary: dict[str, Any], table: str) -> str:
    seeds = summary["seeds"]
    return "\n".join([
        "# The survey",
        "",
        f"Written by `uamgpr study` (uamgpr {_version()}): "
        f"{len(summary['scenarios'])} named scenarios × {len(SURVEY_CONTROLLERS)} controllers × seeds "
        f"{seeds[0]}–{seeds[-1]}, the ADIS16470 sensors and a one-step delay on unless a scenario has its own. "
        "The definitions are in `uamgpr.study.survey`'s docs; each job's figures are in `runs/`, the summary in "
        "`survey.json`, a figure per scenario in `figures/`. The tuned controllers show the gain (1/s) or "
        f"cutoff (Hz) the sweep picked within {ACTIVITY_BUDGET:g}× observer_fast's activity.",
        "",
        table,
    ])


def _figure(path: Path, name: str, jobs: list[dict[str, Any]]) -> None:
    from .plotting import _pyplot, save_figure

    plt = _pyplot()
    from matplotlib import ticker

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.2), gridspec_kw={"width_ratios": [3, 2]})
    for k, c in enumerate(SURVEY_CONTROLLERS):
        rmse = [j["controllers"][c]["rmse_deg"] for j in jobs]
        act = [j["controllers"][c]["activity_per_s"] for j in jobs]
        lost = [j["controllers"][c]["lost"] is not None for j in jobs]
        jitter = np.linspace(-0.2, 0.2, len(jobs))
        ok = [i for i, x in enumerate(rmse) if math.isfinite(x) and not lost[i]]
        # The registry's colour; a tuned variant hollow, beside its controller.
        colour = controller_colour(c)
        face = "none" if c.endswith("_tuned") else colour
        ax.scatter(k + jitter[ok], [rmse[i] for i in ok], s=14, facecolors=face, edgecolors=colour, zorder=3)
        for i, gone in enumerate(lost):
            if gone:
                ax.annotate("×", (k + jitter[i], 1.0), xycoords=("data", "axes fraction"), ha="center", va="top",
                            color="red", fontsize=12)  # fmt: skip
        bx.scatter([act[i] for i in ok], [rmse[i] for i in ok], s=14, facecolors=face, edgecolors=colour, label=c)
    truth = statistics.median(j["controllers"]["truth"]["rmse_deg"] for j in jobs)
    classical = statistics.median(j["best_classical"]["rmse_deg"] for j in jobs)
    for a in (ax, bx):
        a.axhline(truth, color=controller_colour("truth"), lw=1, ls="--")
        a.axhline(classical, color="black", lw=1, ls=":")
        a.set_yscale("log")
        a.yaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
        a.yaxis.set_minor_formatter(ticker.NullFormatter())
        a.grid(True, which="both", alpha=0.3)
    ax.text(0.99, truth, "truth (median) ", transform=ax.get_yaxis_transform(), va="top", ha="right", fontsize=8,
            color="0.3")  # fmt: skip
    ax.text(0.01, classical, " best classical (median)", transform=ax.get_yaxis_transform(), va="bottom",
            fontsize=8, color="black")  # fmt: skip
    ax.set_xticks(range(len(SURVEY_CONTROLLERS)), SURVEY_CONTROLLERS, rotation=35, ha="right")
    ax.set_ylabel("tilt RMSE vs disturbance-free (deg)")
    ax.set_title(f"{name}: each seed (× at the top: vehicle lost)")
    budget = statistics.median(j["budget_per_s"] for j in jobs)
    bx.axvline(budget, color="0.3", lw=1, ls="-.")
    bx.text(budget, 0.02, " activity budget", transform=bx.get_xaxis_transform(), fontsize=8, color="0.3")
    bx.set_xscale("log")
    bx.xaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
    bx.xaxis.set_minor_formatter(ticker.NullFormatter())
    bx.set_xlabel("throttle-rate RMS (1/s)")
    bx.set_title("tilt RMSE against actuator activity")
    bx.legend(fontsize=7, ncol=2, loc="best")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
