"""The paper's simulation study (section 4), reproduced: fly the training data, train one
GP per axis, fly each case with four controllers and compute the metrics.

One call per case, :func:`run_case`, returns the flights and the metrics, so that
variations (other disturbances, gains, N, features, seeds) are a keyword away;
:func:`reproduce` runs all three cases and writes figures, ``metrics.json`` and
``metrics.md`` (this is ``uamgpr reproduce --out DIR``).

Controllers: ``nominal`` (no disturbance, no model error, no compensation: the reference
response), ``baseline`` (the disturbance, no compensation), ``observer`` (Chen's
nonlinear disturbance observer, gain :data:`uamgpr._core` default 10/s) and ``gpr``
(one GP per axis, posterior mean as the estimate, latent variance alongside).
"""

from __future__ import annotations

import json
import os
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Literal

from . import _core, scenarios
from ._io import atomic_write
from .data import DEFAULT_FEATURES, PaperDataset, paper_dataset
from .gp import GaussianProcess, GPConvergenceWarning
from .metrics import AXES, flight_metrics
from .simulation import Disturbance, Scenario, SimulationResult, simulate

__all__ = ["CASES", "CONTROLLERS", "CaseResult", "run_case", "reproduce", "write_metrics_markdown"]

CASES = ("case1", "case2_plus30", "case2_minus30")
CONTROLLERS = ("nominal", "baseline", "observer", "gpr")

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
    """One GP per axis fitted to ``dataset`` by maximum likelihood. Hyperparameters that
    end at a bound are reported through ``progress`` (a constant disturbance drives the
    length scales to their upper bound: the function does not vary)."""
    fitted = []
    for i, ds in enumerate(dataset):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", GPConvergenceWarning)
            fitted.append(GaussianProcess(kernel=kernel, n_restarts=n_restarts, seed=seed + i).fit(ds.X, ds.y))
        at_bounds = [str(w.message).split(" is at")[0] for w in caught if issubclass(w.category, GPConvergenceWarning)]
        if at_bounds:
            progress(f"  {ds.axis} GP: at a bound: {', '.join(at_bounds)}")
    return fitted[0], fitted[1], fitted[2]


def gpr_estimator(
    models: Sequence[GaussianProcess], features: Sequence[str], *, with_variance: bool = True
) -> _core.Estimator:
    """The allocation-free core estimator built from three fitted GPs (p, q, r)."""
    return _core.Estimator.gpr([m.to_core() for m in models], list(features), with_variance=with_variance)


def run_case(
    case: str | Scenario,
    *,
    seed: int = 0,
    n_points: int = 50,
    features: Sequence[str] = DEFAULT_FEATURES,
    n_restarts: int = 5,
    kernel: Literal["ard", "isotropic"] = "ard",
    observer_gain: Sequence[float] | None = None,
    progress: Progress = _quiet,
) -> CaseResult:
    """Train on data flown over −30..30 deg with the case's disturbance
    (:func:`uamgpr.data.paper_dataset`), then fly the case with the four controllers and
    compute the metrics (see :mod:`uamgpr.metrics`)."""
    scenario = scenarios.get(case) if isinstance(case, str) else case
    progress(f"{scenario.name}: flying training data (seed {seed}, N = {n_points})")
    dataset = paper_dataset(
        scenario.disturbance, n_points=n_points, seed=seed, features=tuple(features),
        control_rate_hz=scenario.rate_hz,
    )  # fmt: skip
    progress(f"{scenario.name}: training 3 GPs ({kernel}, {n_restarts} restarts)")
    models = train_models(dataset, seed=seed, n_restarts=n_restarts, kernel=kernel, progress=progress)
    progress(f"{scenario.name}: flying nominal, baseline, observer and GPR")
    nominal_scenario = scenario.with_(disturbance=Disturbance.none())
    observer = _core.Estimator.observer(scenario.vehicle, observer_gain)
    flights = {
        "nominal": simulate(nominal_scenario),
        "baseline": simulate(scenario),
        "observer": simulate(scenario, observer),
        "gpr": simulate(scenario, gpr_estimator(models, features)),
    }
    nominal = flights["nominal"]
    metrics = {
        name: flight_metrics(result, None if name == "nominal" else nominal, name in ("observer", "gpr"))
        for name, result in flights.items()
    }
    return CaseResult(scenario, flights, metrics, models, dataset)


def write_metrics_markdown(metrics: dict[str, Any]) -> str:
    """The metrics as Markdown tables, one per case."""
    cols = [
        ("steady_state_error_deg", "steady error (deg)"),
        ("rmse_vs_command_deg", "RMSE vs command (deg)"),
        ("rmse_vs_nominal_deg", "RMSE vs nominal (deg)"),
        ("estimate_rmse_degs2", "estimate RMSE (deg/s²)"),
        ("estimate_rmse_first_s_degs2", "estimate RMSE, first s (deg/s²)"),
    ]
    lines = ["# Metrics", "", "Steady error: worst over the steps of the mean absolute error in the last second before each new step.", ""]
    for case, by_controller in metrics.items():
        lines += [f"## {case}", "", "| controller | axis | " + " | ".join(c[1] for c in cols) + " |"]
        lines.append("|---|---|" + "---|" * len(cols))
        for controller, by_axis in by_controller.items():
            for axis in AXES:
                m = by_axis[axis]
                cells = [f"{m[k]:.4f}" if k in m else "–" for k, _ in cols]
                lines.append(f"| {controller} | {axis} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def _write_text(path: Path, text: str) -> None:
    def write(f: IO[bytes]) -> None:
        f.write(text.encode())

    atomic_write(path, write)


def reproduce(
    out: str | os.PathLike[str], *, seed: int = 0, n_points: int = 50, figures: bool = True,
    progress: Progress = _quiet, cases: Sequence[str] = CASES,
) -> dict[str, Any]:  # fmt: skip
    """Run every case, write figures, ``metrics.json`` and ``metrics.md`` into ``out``."""
    out_dir = Path(out)
    results = {}
    for case in cases:
        results[case] = run_case(case, seed=seed, n_points=n_points, progress=progress)
    metrics = {case: r.metrics for case, r in results.items()}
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
