"""Training the compensator's models: one GP per axis fitted to a data set
(:func:`train_models`), and the hybrid's structure-aware models
(:func:`train_structure_models`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Literal

from ..sim.scenario import Scenario
from .data import AxisDataset, PaperDataset, paper_dataset
from .features import STRUCTURE_FEATURES
from .gp import GaussianProcess

__all__ = [
    "HYBRID_POINTS", "IDENTIFICATION_STEPS", "Progress", "identification_scenario", "train_models",
    "train_structure_models",
]  # fmt: skip

#: Training points per axis of the hybrid's and online's structure-aware GP (drawn from
#: the whole flight, so that the transients are represented).
HYBRID_POINTS = 150
#: Step commands of the structure-aware GP's identification flight, 5 s apart: 40 s, the
#: paper's training flight. (``benches/scenario_trained.py``, seeds 0-9: 16 steps close
#: 45 % and 46 % of the gap between INDI and truth in gust and turbulence against 36 % and
#: 40 %, but spread the 150 points thinner over case 2's transients: without sensors
#: hybrid_indi's pitch RMSE at −30 % rose from within 5 % of truth to 1.13×, INDI's 1.17×.)
IDENTIFICATION_STEPS = 8
#: Added to the scenario's turbulence seed for the identification flight's own
#: realisation of it.
IDENTIFICATION_TURBULENCE_SEED = 1_000_003

Progress = Callable[[str], None]


def _quiet(_: str) -> None:
    pass


def train_models(
    dataset: PaperDataset, *, seed: int = 0, n_restarts: int = 5, kernel: Literal["ard", "isotropic"] = "ard",
    progress: Progress = _quiet,
) -> tuple[GaussianProcess, GaussianProcess, GaussianProcess]:  # fmt: skip
    """One GP per axis fitted to ``dataset`` by maximum likelihood. Hyperparameters at a
    bound are reported through ``progress``: they are findings about the data (a
    constant disturbance drives the length scales to their upper bound: the inputs do
    not matter), not faults; the fit warns only where :mod:`uamgpr.learn.gp` says."""
    fitted = []
    for i, ds in enumerate(dataset):
        gp = GaussianProcess(kernel=kernel, n_restarts=n_restarts, seed=seed + i)
        gp.fit(ds.X, ds.y, context=ds.context)
        fitted.append(gp)
        summary = _bounds_summary(gp, ds)
        if summary:
            progress(f"  {ds.axis} GP at a bound: {summary}")
    return fitted[0], fitted[1], fitted[2]


def identification_scenario(scenario: Scenario) -> Scenario:
    """Where the structure-aware GP's training flight is flown: ``scenario``'s vehicle,
    gains, allocation, disturbance and steady conditions (failed rotors, CG offset, rotor
    aerodynamics, mean wind, and turbulence of the same kind in a realisation of its own),
    as an identification flight in the same conditions would meet them; without what
    happens at a moment of one flight (gusts, events) and without sensor errors (the
    targets are differences of the true rates)."""
    turbulence = scenario.turbulence
    if turbulence is not None:
        turbulence = dataclasses.replace(turbulence, seed=turbulence.seed + IDENTIFICATION_TURBULENCE_SEED)
    return scenario.with_(name=f"{scenario.name}_identification", gusts=(), events=(), sensors=None,
                          turbulence=turbulence)  # fmt: skip


def train_structure_models(
    scenario: Scenario, *, seed: int = 0, n_restarts: int = 5, kernel: Literal["ard", "isotropic"] = "ard",
    progress: Progress = _quiet, n_points: int = HYBRID_POINTS, n_steps: int = IDENTIFICATION_STEPS,
    features: Sequence[str] = STRUCTURE_FEATURES, identification: Scenario | None = None,
) -> tuple[GaussianProcess, GaussianProcess, GaussianProcess]:  # fmt: skip
    """The hybrid's models (``structure_models`` of :func:`controller_flight`): one GP per
    axis on ``features`` (:data:`uamgpr.learn.features.STRUCTURE_FEATURES`), ``n_points``
    (:data:`HYBRID_POINTS`) points drawn from the whole training flight (``settle=0``, so
    that the transients are represented): ``n_steps`` (:data:`IDENTIFICATION_STEPS`) step
    commands flown in ``identification`` (:func:`identification_scenario` of ``scenario``)
    at the scenario's control rate. The studies vary the options; the controllers fly the
    defaults."""
    structure = paper_dataset(
        scenario.disturbance, n_points=n_points, seed=seed, features=features, control_rate_hz=scenario.rate_hz,
        settle=0.0, n_steps=n_steps,
        scenario=identification_scenario(scenario) if identification is None else identification,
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
