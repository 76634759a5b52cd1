"""The paper's simulation study (section 4), reproduced and extended: fly the training
data, train one GP per axis, fly each case with every controller and compute the metrics.

One call per case, :func:`run_case`, returns the flights and the metrics, so that
variations (other disturbances, gains, N, features, seeds) are a keyword away;
:func:`reproduce` runs all three cases and writes figures, ``metrics.json`` and
``metrics.md`` (this is ``uamgpr reproduce --out DIR``).

Controllers (:data:`CONTROLLERS`):

* ``nominal``: no disturbance, no model error, no compensation (the reference response);
* ``baseline``: the disturbance, no compensation;
* ``observer``: Chen's nonlinear disturbance observer, L = 10/s (:data:`OBSERVER_GAIN`);
* ``observer_fast``: the same observer well tuned, L = 30/s (:data:`OBSERVER_FAST_GAIN`);
* ``gpr``: the paper's, one GP per axis on eq. 38's inputs trained offline on quasi-steady
  data, posterior mean as the estimate, latent variance alongside;
* ``hybrid``: GP + observer (``_core.Estimator.hybrid``): a GP on the structure-aware
  inputs (:data:`uamgpr.data.STRUCTURE_FEATURES`, with the acting moment), trained offline
  on data drawn from the whole training flight, transients included, as variance-weighted
  feed-forward, and the L = 30/s observer on the residual;
* ``online``: GP + observer learning in flight (``_core.Estimator.online``), on eq. 38's
  inputs, warm-started from the paper's offline models (a moment feature learnt in closed
  loop would teach the GP its own estimate: M ≈ −I d̂ there).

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
import numbers
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Literal

import numpy as np

from . import _core, scenarios
from ._io import atomic_write, check_output_dir
from .data import DEFAULT_FEATURES, STRUCTURE_FEATURES, AxisDataset, PaperDataset, paper_dataset
from .errors import ParameterError
from .gp import GaussianProcess
from .metrics import AXES, change_metrics, flight_metrics
from .simulation import Disturbance, DisturbanceChange, Scenario, SimulationResult, simulate

__all__ = [
    "CASES",
    "CLAIMS",
    "CONTROLLERS",
    "CAMPAIGN_CONTROLLERS",
    "CORE_CAPACITY",
    "MAX_SEED",
    "MODEL_CONTROLLERS",
    "OBSERVER_FAST_GAIN",
    "OBSERVER_GAIN",
    "CaseResult",
    "MODEL_CONTROLLERS",
    "check_reproduce_arguments",
    "controller_flight",
    "output_names",
    "run_case",
    "reproduce",
    "train_models",
    "gpr_estimator",
    "PRECISION_CASES",
    "precision_metrics",
    "train_structure_models",
    "write_metrics_markdown",
]

CASES = ("case1", "case2_plus30", "case2_minus30", "disturbance_change")
CONTROLLERS = ("nominal", "baseline", "observer", "observer_fast", "gpr", "hybrid", "online")
#: Controllers that fly trained GP models (:func:`controller_flight` needs ``models``;
#: ``hybrid`` also its structure-aware ``structure_models``).
MODEL_CONTROLLERS = ("gpr", "hybrid", "online")
#: The controllers a Monte Carlo campaign can fly: all but ``hybrid``, whose second,
#: structure-aware model set campaigns do not train yet.
CAMPAIGN_CONTROLLERS = tuple(c for c in CONTROLLERS if c != "hybrid")
#: Controllers that estimate the disturbance.
ESTIMATING = ("observer", "observer_fast", "gpr", "hybrid", "online")
#: Most training points per axis a core GP built from Python holds.
CORE_CAPACITY: int = _core.CORE_GP_CAPACITY
#: Chen's observer gain L (1/s) of ``observer``: a 0.1 s time constant.
OBSERVER_GAIN = 10.0
#: The well-tuned observer of ``observer_fast`` and of the hybrid's residual (1/s).
OBSERVER_FAST_GAIN = 30.0
#: When the disturbance of ``disturbance_change`` changes (s), and to what (deg/s²).
CHANGE_TIME = 5.0
CHANGED_DISTURBANCE_DEG = (-30.0, 60.0, 20.0)
#: Training points per axis of the hybrid's and online's structure-aware GP (drawn from
#: the whole flight, so that the transients are represented).
HYBRID_POINTS = 150
#: The online estimator's learning window (points per axis), insertion threshold
#: (rad/s²), shortest interval between insertions (s) and the largest body rate at which
#: an axis learns (rad/s, 0.11 deg/s: steady flight only; at 0.05 rad/s learning caught
#: the saturated transients of case 2, whose moment-driven estimates eq. 38's inputs
#: cannot explain, and the yaw estimate diverged, at 0.01 rad/s it still rang; README).
ONLINE_WINDOW = 200
ONLINE_ERROR_THRESHOLD = 0.02
ONLINE_MIN_INTERVAL = 0.02
ONLINE_MAX_RATE = 0.002
#: Largest seed: the GP of axis i uses ``seed + i`` and numpy's ``RandomState`` takes
#: seeds below 2³².
MAX_SEED = 2**31 - 1

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    pass


@dataclass(frozen=True, eq=False)
class CaseResult:
    """The flights of one case (by controller), their metrics, and the trained GPs."""

    scenario: Scenario
    flights: dict[str, SimulationResult]
    metrics: dict[str, dict[str, dict[str, float | list[float]]]]
    models: tuple[GaussianProcess, GaussianProcess, GaussianProcess]
    dataset: PaperDataset = field(repr=False)


def train_models(
    dataset: PaperDataset, *, seed: int = 0, n_restarts: int = 5, kernel: Literal["ard", "isotropic"] = "ard",
    progress: Progress = _quiet,
) -> tuple[GaussianProcess, GaussianProcess, GaussianProcess]:  # fmt: skip
    """One GP per axis fitted to ``dataset`` by maximum likelihood. Hyperparameters at a
    bound are reported through ``progress``: they are findings about the data (a
    constant disturbance drives the length scales to their upper bound: the inputs do
    not matter), not faults; the fit warns only where :mod:`uamgpr.gp` says."""
    fitted = []
    for i, ds in enumerate(dataset):
        gp = GaussianProcess(kernel=kernel, n_restarts=n_restarts, seed=seed + i)
        gp.fit(ds.X, ds.y, context=ds.context)
        fitted.append(gp)
        summary = _bounds_summary(gp, ds)
        if summary:
            progress(f"  {ds.axis} GP at a bound: {summary}")
    return fitted[0], fitted[1], fitted[2]


def train_structure_models(
    scenario: Scenario, *, seed: int = 0, n_restarts: int = 5, kernel: Literal["ard", "isotropic"] = "ard",
    progress: Progress = _quiet,
) -> tuple[GaussianProcess, GaussianProcess, GaussianProcess]:  # fmt: skip
    """The hybrid's models (``structure_models`` of :func:`controller_flight`): one GP per
    axis on :data:`uamgpr.data.STRUCTURE_FEATURES`, :data:`HYBRID_POINTS` points drawn
    from the whole training flight (``settle=0``, so that the transients are represented)
    flown with ``scenario``'s disturbance at its control rate."""
    structure = paper_dataset(
        scenario.disturbance, n_points=HYBRID_POINTS, seed=seed, features=STRUCTURE_FEATURES,
        control_rate_hz=scenario.rate_hz, settle=0.0,
    )  # fmt: skip
    return train_models(structure, seed=seed, n_restarts=n_restarts, kernel=kernel, progress=progress)


def _bounds_summary(gp: GaussianProcess, ds: AxisDataset) -> str:
    """``bounds_reached_`` in words, length scales named by their feature."""
    groups: dict[str, list[str]] = {}
    for name, side in gp.bounds_reached_:
        if name.startswith("length_scale["):
            feature = ds.features[int(name[len("length_scale[") : -1])]
            groups.setdefault(f"length scale {side}", []).append(feature)
        else:
            groups.setdefault(f"{name.replace('_', ' ')} {side}", [])
    return "; ".join(f"{key} ({', '.join(v)})" if v else key for key, v in groups.items())


def gpr_estimator(
    models: Sequence[GaussianProcess], features: Sequence[str], *, with_variance: bool = True,
    actuator_time_constant: float = 0.0, dtype: Literal["float64", "float32"] = "float64",
) -> _core.Estimator:  # fmt: skip
    """The allocation-free core estimator built from three fitted GPs (p, q, r), in
    ``dtype`` (``float32``: the models rounded to f32 and the compensator run in f32
    inside the f64 loop, as a single-precision flight computer would)."""
    return _core.Estimator.gpr(
        [m.to_core(dtype) for m in models], list(features), with_variance=with_variance,
        actuator_time_constant=actuator_time_constant, dtype=dtype,
    )  # fmt: skip


#: Cases whose ``gpr`` flight :func:`reproduce` flies again with the f32 compensator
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


def controller_flight(
    name: str, scenario: Scenario, models: Sequence[GaussianProcess] | None = None, *,
    features: Sequence[str] = DEFAULT_FEATURES, observer_gain: Sequence[float] | None = None,
    with_variance: bool = True, structure_models: Sequence[GaussianProcess] | None = None,
) -> tuple[Scenario, _core.Estimator | None]:  # fmt: skip
    """What controller ``name`` (one of :data:`CONTROLLERS`) flies for ``scenario``: the
    scenario (``nominal`` flies it without disturbance, model error or disturbance changes) and the
    estimator (None: no compensation). ``gpr`` and ``online`` need ``models`` (on
    ``features``), ``hybrid`` needs ``structure_models`` (on
    :data:`uamgpr.data.STRUCTURE_FEATURES`). ``observer_gain`` replaces ``observer``'s
    L = 10/s."""
    if name not in CONTROLLERS:
        raise ParameterError("controller", f"must be one of {', '.join(CONTROLLERS)}, got {name!r}")
    vehicle = scenario.vehicle
    fast = (OBSERVER_FAST_GAIN,) * 3
    if name == "nominal":
        events = tuple(e for e in scenario.events if not isinstance(e, DisturbanceChange))
        return scenario.with_(disturbance=Disturbance.none(), events=events), None
    if name == "baseline":
        return scenario, None
    if name == "observer":
        return scenario, _core.Estimator.observer(vehicle, observer_gain or (OBSERVER_GAIN,) * 3)
    if name == "observer_fast":
        return scenario, _core.Estimator.observer(vehicle, fast)
    if name == "hybrid":
        if structure_models is None:
            raise ParameterError("controller", "'hybrid' needs structure-aware models (structure_models)")
        cores = [m.to_core() for m in structure_models]
        return scenario, _core.Estimator.hybrid(cores, list(STRUCTURE_FEATURES), vehicle, fast)
    if models is None:
        raise ParameterError("controller", f"{name!r} needs trained models")
    if name == "online":
        # On eq. 38's inputs, warm-started from the paper's models: in closed loop the
        # acting moment compensates the disturbance (M ≈ −I d̂), so points learnt in flight
        # on a moment feature would teach the GP d̂ as a function of itself, a positive
        # feedback that diverges.
        return scenario, _core.Estimator.online(
            [m.to_core() for m in models], list(features), vehicle, fast,
            window=ONLINE_WINDOW, error_threshold=ONLINE_ERROR_THRESHOLD, min_interval=ONLINE_MIN_INTERVAL,
            max_rate=ONLINE_MAX_RATE,
        )  # fmt: skip
    return scenario, gpr_estimator(models, features, with_variance=with_variance)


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
    change) (:func:`uamgpr.data.paper_dataset`), then fly the case with ``controllers``
    and compute the metrics (see :mod:`uamgpr.metrics`). ``controllers`` defaults to
    :data:`CONTROLLERS`; ``observer_gain`` replaces ``observer``'s L = 10/s."""
    scenario = case_scenario(case) if isinstance(case, str) else case
    if controllers is None:
        controllers = CONTROLLERS
    unknown = [c for c in controllers if c not in CONTROLLERS]
    if unknown or "nominal" not in controllers:
        raise ParameterError("controllers", f"must include 'nominal' and name only {CONTROLLERS}, got {unknown}")
    vehicle = scenario.vehicle
    progress(f"{scenario.name}: flying training data (seed {seed}, N = {n_points})")
    dataset = paper_dataset(
        scenario.disturbance, n_points=n_points, seed=seed, features=tuple(features),
        control_rate_hz=scenario.rate_hz,
    )  # fmt: skip
    progress(f"{scenario.name}: training 3 GPs ({kernel}, {n_restarts} restarts)")
    models = train_models(dataset, seed=seed, n_restarts=n_restarts, kernel=kernel, progress=progress)
    structured = None
    if "hybrid" in controllers:
        progress(f"{scenario.name}: structure-aware training data and GPs (N = {HYBRID_POINTS})")
        structured = train_structure_models(scenario, seed=seed, n_restarts=n_restarts, kernel=kernel, progress=progress)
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
        m = flight_metrics(result, None if name == "nominal" else nominal, name in ESTIMATING)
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
        ("rmse_vs_nominal_deg", "RMSE vs nominal (deg)"),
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
                cells = [f"{m[k]:.4f}" if k in m else "–" for k, _ in present]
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
    if not isinstance(seed, numbers.Integral) or isinstance(seed, bool) or not 0 <= int(seed) <= MAX_SEED:
        raise ParameterError(f"{seed_name} must be an integer in 0 … {MAX_SEED}, got {seed!r}")
    if (
        not isinstance(n_points, numbers.Integral)
        or isinstance(n_points, bool)
        or not 1 <= int(n_points) <= CORE_CAPACITY
    ):
        raise ParameterError(
            f"{n_name} must be an integer in 1 … {CORE_CAPACITY} (the core GP's capacity), got {n_points!r}"
        )
    known = (*scenarios.names(), "disturbance_change")
    for case in cases:
        if case not in known:
            raise ParameterError(f"cases has an unknown scenario {case!r}; choose from {', '.join(known)}")
    if figures:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise ParameterError(
                "figures need matplotlib: pip install 'uamgpr[plot]', or ask for metrics only (--no-figures)"
            ) from None
    return check_output_dir(out, output_names(cases, figures), out_name)


def reproduce(
    out: str | os.PathLike[str], *, seed: int = 0, n_points: int = 50, figures: bool = True,
    progress: Progress = _quiet, cases: Sequence[str] = CASES,
) -> dict[str, Any]:  # fmt: skip
    """Run every case, write figures, ``metrics.json`` and ``metrics.md`` into ``out``
    (created if needed). Every argument and the output directory are checked first
    (:func:`check_reproduce_arguments`), so a bad one costs no training or flying."""
    out_dir = check_reproduce_arguments(out, seed=seed, n_points=n_points, figures=figures, cases=cases)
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
