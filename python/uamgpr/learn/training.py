"""Training the compensator's models: one GP per axis fitted to a data set
(:func:`train_models`), and the hybrid's structure-aware models
(:func:`train_structure_models`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from ..sim.scenario import Scenario
from .data import AxisDataset, PaperDataset, paper_dataset
from .features import STRUCTURE_FEATURES
from .gp import GaussianProcess

__all__ = ["HYBRID_POINTS", "Progress", "train_models", "train_structure_models"]

#: Training points per axis of the hybrid's and online's structure-aware GP (drawn from
#: the whole flight, so that the transients are represented).
HYBRID_POINTS = 150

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


def train_structure_models(
    scenario: Scenario, *, seed: int = 0, n_restarts: int = 5, kernel: Literal["ard", "isotropic"] = "ard",
    progress: Progress = _quiet,
) -> tuple[GaussianProcess, GaussianProcess, GaussianProcess]:  # fmt: skip
    """The hybrid's models (``structure_models`` of :func:`controller_flight`): one GP per
    axis on :data:`uamgpr.learn.features.STRUCTURE_FEATURES`, :data:`HYBRID_POINTS` points drawn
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
