"""The paper's simulation study (section 4), reproduced and extended: fly the training
data, train one GP per axis, fly each case with every controller and compute the metrics.

One call per case, :func:`run_case`, returns the flights and the metrics, so that
variations (other disturbances, gains, N, features, seeds) are a keyword away;
:func:`reproduce` runs all three cases and writes figures, ``metrics.json`` and
``metrics.md`` (this is ``uamgpr reproduce --out DIR``).

Controllers (:data:`CONTROLLERS`): the registry of :mod:`uamgpr.learn.controllers`
(``nominal``, ``baseline``, ``observer``, ``observer_fast``, ``gpr``, ``hybrid``,
``online``); training is :mod:`uamgpr.learn.training`. Both are re-exported here under
their old names.

Precision (:func:`precision_metrics`, ``metrics["precision"]``): for case 1 and case 2
(:data:`PRECISION_CASES`) the ``gpr`` flight is flown again with the compensator in f32,
as a single-precision flight computer holds it, and the attitude difference to the f64
flight is reported per axis (largest and RMS, deg).

Cases (:data:`CASES`): the paper's case 1 and case 2 (±30 % inertia), and
``disturbance_change``: case 1 until t = 5 s, then the disturbance jumps to
(−30, 60, 20) deg/s², a value never in the training data.
"""

from __future__ import annotations
import json
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Literal

import numpy as np

from .._io import atomic_write, check_output_dir
from ..errors import ParameterError
from ..learn.controllers import (
    CAMPAIGN_CONTROLLERS,
    CONTROLLERS,
    CORE_CAPACITY,
    ESTIMATING,
    MODEL_CONTROLLERS,
    OBSERVER_FAST_GAIN,
    OBSERVER_GAIN,
    ONLINE_ERROR_THRESHOLD,
    ONLINE_MAX_RATE,
    ONLINE_MIN_INTERVAL,
    ONLINE_WINDOW,
    controller_flight,
    gpr_estimator,
)
from ..learn.data import PaperDataset, paper_dataset
from ..learn.features import DEFAULT_FEATURES
from ..learn.gp import GaussianProcess
from ..learn.training import HYBRID_POINTS, Progress, train_models, train_structure_models
from ..sim.conditions import DisturbanceChange
from ..sim.flight import SimulationResult, simulate
from ..sim import scenarios
from ..sim.metrics import AXES, change_metrics, flight_metrics
from ..sim.scenario import Scenario
from ..validation import SEED_MAX, flag, integer_in
from ..validation import seed as check_seed

__all__ = [
    "CAMPAIGN_CONTROLLERS",
    "CASES",
    "CHANGED_DISTURBANCE_DEG",
    "CHANGE_TIME",
    "CLAIMS",
    "CONTROLLERS",
    "CORE_CAPACITY",
    "ESTIMATING",
    "HYBRID_POINTS",
    "MAX_SEED",
    "MODEL_CONTROLLERS",
    "OBSERVER_FAST_GAIN",
    "OBSERVER_GAIN",
    "ONLINE_ERROR_THRESHOLD",
    "ONLINE_MAX_RATE",
    "ONLINE_MIN_INTERVAL",
    "ONLINE_WINDOW",
    "PRECISION_CASES",
    "CaseResult",
    "case_models",
    "case_scenario",
    "check_reproduce_arguments",
    "controller_flight",
    "gpr_estimator",
    "main_progress",
    "output_names",
    "precision_metrics",
    "reproduce",
    "run_case",
    "train_models",
    "train_structure_models",
    "write_metrics_markdown",
]

CASES = ("case1", "case2_plus30", "case2_minus30", "disturbance_change")
#: The directory of ``out`` that :func:`reproduce` writes the trained models into, when asked.
MODELS_DIR = "models"
#: When the disturbance of ``disturbance_change`` changes (s), and to what (deg/s²).
CHANGE_TIME = 5.0
CHANGED_DISTURBANCE_DEG = (-30.0, 60.0, 20.0)
#: Largest seed of the study (:data:`uamgpr.validation.SEED_MAX`: the GP of axis i uses
#: ``seed + i`` and numpy's ``RandomState`` takes seeds below 2³²).
MAX_SEED = SEED_MAX


def _quiet(_: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class CaseResult:
    """The flights of one case (by controller), their metrics, and the trained GPs."""

    scenario: Scenario
    flights: dict[str, SimulationResult]
    metrics: dict[str, dict[str, dict[str, float | list[float] | None]]]
    models: tuple[GaussianProcess, GaussianProcess, GaussianProcess]
    dataset: PaperDataset = field(repr=False)


#: (:func:`precision_metrics`).
PRECISION_CASES = ("case1", "case2_plus30", "case2_minus30")


def precision_metrics(result: CaseResult) -> dict[str, dict[str, float]]:
    """f32 against f64 over a whole flight: the case's ``gpr`` flight (f64 compensator)
    flown again with the same models rounded to f32 and the compensator in f32
    (:func:`gpr_estimator` with ``dtype="float32"``; plant and autopilot stay f64), and
    per axis (roll, pitch, yaw) the largest and the RMS difference of the attitude
    between the two flights (deg): ``max_attitude_difference_deg``,
    ``rms_attitude_difference_deg``."""
    reference = result.flights["gpr"]
    f32 = simulate(result.scenario, gpr_estimator(result.models, result.dataset.roll.features, dtype="float32"))
    diff = np.degrees(f32.euler - reference.euler)
    return {
        axis: {
            "max_attitude_difference_deg": float(np.max(np.abs(diff[:, i]))),
            "rms_attitude_difference_deg": float(np.sqrt(np.mean(diff[:, i] ** 2))),
        }
        for i, axis in enumerate(AXES)
    }


def case_scenario(case: str) -> Scenario:
    """The scenario of a case of :data:`CASES` (``disturbance_change`` is built here, the
    others are named scenarios)."""
    if case == "disturbance_change":
        base = scenarios.get("case1")
        return base.with_(
            name="disturbance_change",
            description=f"Case 1, then at t = {CHANGE_TIME:g} s the disturbance becomes "
            f"({', '.join(f'{v:g}' for v in CHANGED_DISTURBANCE_DEG)}) deg/s²",
            events=(DisturbanceChange.rate_deg(CHANGE_TIME, *CHANGED_DISTURBANCE_DEG),),
        )
    return scenarios.get(case)


def case_models(
    scenario: Scenario, *, seed: int = 0, n_points: int = 50, features: Sequence[str] = DEFAULT_FEATURES,
    n_restarts: int = 5, kernel: Literal["ard", "isotropic"] = "ard", structure: bool = True,
    progress: Progress = _quiet,
) -> tuple[PaperDataset, tuple[GaussianProcess, GaussianProcess, GaussianProcess],
           tuple[GaussianProcess, GaussianProcess, GaussianProcess] | None]:  # fmt: skip
    """What :func:`run_case` trains for ``scenario``: the training data flown over −30..30
    deg with its disturbance (before any change), the three GPs on them (``gpr`` and
    ``online`` fly them), and, if ``structure``, the structure-aware GPs ``hybrid`` flies."""
    progress(f"{scenario.name}: flying training data (seed {seed}, N = {n_points})")
    dataset = paper_dataset(
        scenario.disturbance, n_points=n_points, seed=seed, features=tuple(features),
        control_rate_hz=scenario.rate_hz,
    )  # fmt: skip
    progress(f"{scenario.name}: training 3 GPs ({kernel}, {n_restarts} restarts)")
    models = train_models(dataset, seed=seed, n_restarts=n_restarts, kernel=kernel, progress=progress)
    structured = None
    if structure:
        progress(f"{scenario.name}: structure-aware training data and GPs (N = {HYBRID_POINTS})")
        structured = train_structure_models(scenario, seed=seed, n_restarts=n_restarts, kernel=kernel, progress=progress)
    return dataset, models, structured


def run_case(
    case: str | Scenario,
    *,
    seed: int = 0,
    n_points: int = 50,
    features: Sequence[str] = DEFAULT_FEATURES,
    n_restarts: int = 5,
    kernel: Literal["ard", "isotropic"] = "ard",
    observer_gain: Sequence[float] | None = None,
    controllers: Sequence[str] | None = None,
    progress: Progress = _quiet,
) -> CaseResult:
    """Train on data flown over −30..30 deg with the case's disturbance (before any
    change) (:func:`uamgpr.learn.data.paper_dataset`), then fly the case with ``controllers``
    and compute the metrics (see :mod:`uamgpr.sim.metrics`). ``seed`` is 0 …
    :data:`MAX_SEED` (:data:`uamgpr.validation.SEED_MAX`). ``controllers`` defaults to
    :data:`CONTROLLERS`; ``observer_gain`` replaces ``observer``'s L = 10/s."""
    check_seed("seed", seed)
    scenario = case_scenario(case) if isinstance(case, str) else case
    if controllers is None:
        controllers = CONTROLLERS
    unknown = [c for c in controllers if c not in CONTROLLERS]
    if unknown:
        raise ParameterError("controllers", f"must name only {', '.join(CONTROLLERS)}; unknown: {', '.join(unknown)}")
    if "nominal" not in controllers:
        raise ParameterError("controllers", "must include 'nominal' (the reference response the metrics compare with)")
    dataset, models, structured = case_models(
        scenario, seed=seed, n_points=n_points, features=features, n_restarts=n_restarts, kernel=kernel,
        structure=bool({"hybrid", "hybrid_indi"} & set(controllers)), progress=progress,
    )  # fmt: skip
    progress(f"{scenario.name}: flying {', '.join(controllers)}")
    flights = {}
    for name in controllers:
        fly, estimator = controller_flight(
            name, scenario, models, features=features, observer_gain=observer_gain, structure_models=structured
        )
        flights[name] = simulate(fly, estimator)
    nominal = flights["nominal"]
    metrics = {}
    for name, result in flights.items():
        m: dict[str, dict[str, float | list[float] | None]] = {
            axis: {**values} for axis, values in flight_metrics(result, None if name == "nominal" else nominal,
                                                               name in ESTIMATING).items()
        }  # fmt: skip
        if scenario.name == "disturbance_change" and name != "nominal":
            for axis, extra in change_metrics(result, CHANGE_TIME, name in ESTIMATING).items():
                m[axis].update(extra)
        metrics[name] = m
    return CaseResult(scenario, flights, metrics, models, dataset)


#: What each case's table supports: the paper figure and its claim, and which columns
#: carry it.
CLAIMS: dict[str, str] = {
    "case1": (
        "Supports **Fig. 5(a)** (`case1_attitude.png`): *\"bias type error appears when any disturbance "
        "rejection algorithm is not applied\"*: the baseline's steady error is τ_outer·τ_inner·d = 2.5 deg "
        "in roll and pitch, while the observer's and the GPR's are near zero and their RMSE against the "
        "nominal response is small (*\"can accurately track the commands similar to the nominal response\"*). "
        "Supports **Fig. 5(b)** (`case1_estimates.png`): *\"the GPR can estimate given disturbance accurately, "
        "including the transient phase, unlike [...] the nonlinear disturbance observer\"*: compare the "
        "estimate RMSE over the first second, GPR against observer."
    ),
    "case2_plus30": (
        "Supports **Fig. 6** (`case2_plus30_attitude.png`, `case2_plus30_estimates.png`), plant inertia "
        "+30 %: *\"the primary issue, a bias type error, is completely controlled\"*: the steady error "
        "(worst over the steps) of the GPR and the observer against the baseline's; *\"a slight difference "
        "in the transient phase when compared to the nominal response\"*: the RMSE against the nominal "
        "response. The estimate RMSE includes the transients, where the lumped disturbance the model sees "
        "depends on the moment applied and the quasi-steady training data do not show it."
    ),
    "case2_minus30": (
        "Supports **Fig. 6** (`case2_minus30_attitude.png`, `case2_minus30_estimates.png`), plant inertia "
        "−30 %: the same two claims as for +30 %."
    ),
    "disturbance_change": (
        "Beyond the paper (`disturbance_change_attitude.png`, `disturbance_change_estimates.png`): case 1 "
        "until t = 5 s, then the disturbance jumps to (−30, 60, 20) deg/s², never in the training data. "
        "The paper's offline `gpr` keeps compensating the old disturbance (its steady error and its "
        "estimate RMSE after the change); `hybrid` (GP + observer on the residual) and `online` (the "
        "hybrid learning in flight) recover: steady error, `recovery_time_s` (from the change until the "
        "error stays below 0.1 deg) and `estimate_rmse_after_change_degs2` (over the 2 s after it)."
    ),
}


def write_metrics_markdown(metrics: dict[str, Any]) -> str:
    """The metrics as Markdown tables, one per case, each saying which paper figure and
    claim it supports (:data:`CLAIMS`)."""
    cols = [
        ("steady_state_error_deg", "steady error (deg)"),
        ("rmse_vs_command_deg", "RMSE vs command (deg)"),
        ("rmse_vs_disturbance_free_deg", "RMSE vs disturbance-free (deg)"),
        ("estimate_rmse_degs2", "estimate RMSE (deg/s²)"),
        ("estimate_rmse_first_s_degs2", "estimate RMSE, first s (deg/s²)"),
        ("estimate_rmse_after_change_degs2", "estimate RMSE, 2 s after the change (deg/s²)"),
        ("recovery_time_s", "recovery time (s)"),
    ]
    lines = [
        "# Metrics",
        "",
        "Reproduces section 4 of Yoon, Lee & Tahk (2022). Steady error: worst over the steps of the mean "
        "absolute error in the last second before each new step. Angles in degrees, disturbances in deg/s²; "
        "the definitions are in `uamgpr.metrics`.",
        "",
    ]
    for case, by_controller in metrics.items():
        if case == "precision":
            continue
        present = [c for c in cols if any(c[0] in a for by_axis in by_controller.values() for a in by_axis.values())]
        lines += [f"## {case}", ""]
        if case in CLAIMS:
            lines += [CLAIMS[case], ""]
        lines += ["| controller | axis | " + " | ".join(c[1] for c in present) + " |"]
        lines.append("|---|---|" + "---|" * len(present))
        for controller, by_axis in by_controller.items():
            for axis in AXES:
                m = by_axis[axis]
                cells = [_cell(m, k) for k, _ in present]
                lines.append(f"| {controller} | {axis} | " + " | ".join(cells) + " |")
        lines.append("")
    if "precision" in metrics:
        lines += [
            "## f32 against f64 compensator",
            "",
            "Each case's `gpr` flight flown again with the same models rounded to f32 and the compensator "
            "in f32 (plant and autopilot in f64): the attitude difference between the two flights (deg).",
            "",
            "| case | axis | max difference (deg) | RMS difference (deg) |",
            "|---|---|---|---|",
        ]
        for case, by_axis in metrics["precision"].items():
            for axis in AXES:
                m = by_axis[axis]
                lines.append(
                    f"| {case} | {axis} | {m['max_attitude_difference_deg']:.3e} | {m['rms_attitude_difference_deg']:.3e} |"
                )
        lines.append("")
    return "\n".join(lines)


def _cell(m: dict[str, Any], key: str) -> str:
    """A table cell: the value to 4 decimals, "–" where the metric does not apply, and
    "never" for a recovery time of a controller that never recovered."""
    if key not in m:
        return "–"
    if m[key] is None:
        return "never"
    return f"{m[key]:.4f}"


def _write_text(path: Path, text: str) -> None:
    def write(f: IO[bytes]) -> None:
        f.write(text.encode())

    atomic_write(path, write)


def output_names(cases: Sequence[str] = CASES, figures: bool = True) -> list[str]:
    """The files :func:`reproduce` writes into its directory."""
    names = ["metrics.json", "metrics.md"]
    if figures:
        names += [f"{case}_{kind}.png" for case in cases for kind in ("attitude", "estimates")]
    return names


def check_reproduce_arguments(
    out: str | os.PathLike[str], *, seed: object = 0, n_points: object = 50, figures: bool = True,
    cases: Sequence[str] = CASES, names: tuple[str, str, str] = ("out", "seed", "n_points"),
) -> Path:  # fmt: skip
    """Everything :func:`reproduce` needs, checked before any work: the seed
    (0 … :data:`MAX_SEED`), the number of points (1 … :data:`CORE_CAPACITY`), the cases, matplotlib for figures, and the output directory
    (:func:`uamgpr._io.check_output_dir`). ``names`` are the arguments' names in the
    messages (the CLI passes its option names). Returns the output directory."""
    out_name, seed_name, n_name = names
    check_seed(seed_name, seed)
    integer_in(n_name, n_points, 1, CORE_CAPACITY, " (the core GP's capacity)")
    known = (*scenarios.names(), "disturbance_change")
    for case in cases:
        if case not in known:
            raise ParameterError("cases", f"has an unknown scenario {case!r}; choose from {', '.join(known)}")
    if figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise ParameterError(
                "figures", "need matplotlib: pip install 'uamgpr[plot]', or ask for metrics only (--no-figures)"
            ) from None
    return check_output_dir(out, output_names(cases, figures), out_name)


def reproduce(
    out: str | os.PathLike[str], *, seed: int = 0, n_points: int = 50, figures: bool = True,
    progress: Progress = _quiet, cases: Sequence[str] = CASES, save_models: bool = False,
) -> dict[str, Any]:  # fmt: skip
    """Run every case, write figures, ``metrics.json`` and ``metrics.md`` into ``out``
    (created if needed), and with ``save_models`` each case's three trained GPs as model
    files, ``out/models/<case>_{roll,pitch,yaw}.json`` (what ``uamgpr simulate --model`` and
    ``uamgpr export`` read). Every argument and the output directory are checked first
    (:func:`check_reproduce_arguments`), so a bad one costs no training or flying."""
    out_dir = check_reproduce_arguments(out, seed=seed, n_points=n_points, figures=figures, cases=cases)
    if flag("save_models", save_models):
        check_output_dir(out_dir / MODELS_DIR, [f"{c}_{a}.json" for c in cases for a in AXES], "--out")
    results = {}
    for case in cases:
        results[case] = run_case(case, seed=seed, n_points=n_points, progress=progress)
    metrics: dict[str, Any] = {case: r.metrics for case, r in results.items()}
    precision = {case: precision_metrics(r) for case, r in results.items() if case in PRECISION_CASES}
    if precision:
        progress(f"{', '.join(precision)}: flown again with the f32 compensator")
        metrics["precision"] = precision
    out_dir.mkdir(parents=True, exist_ok=True)
    _write_text(out_dir / "metrics.json", json.dumps(metrics, indent=2, sort_keys=False) + "\n")
    _write_text(out_dir / "metrics.md", write_metrics_markdown(metrics))
    if save_models:
        for case, r in results.items():
            for axis, model in zip(AXES, r.models):
                model.save(out_dir / MODELS_DIR / f"{case}_{axis}.json")
        progress(f"models written to {out_dir / MODELS_DIR}")
    if figures:
        from .plotting import plot_case

        for case, r in results.items():
            progress(f"{case}: figures")
            plot_case(r.flights, out_dir / f"{case}_attitude.png", out_dir / f"{case}_estimates.png", case)
    return metrics


def main_progress(message: str) -> None:
    """Progress lines on the terminal, with elapsed time."""
    print(f"[{time.perf_counter() - _START:6.1f} s] {message}", file=sys.stderr, flush=True)


_START = time.perf_counter()

