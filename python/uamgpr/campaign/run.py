"""What a worker does: fly one run of a campaign with every controller, the metrics
reduced in the core while flying (no history kept), and record it (:class:`RunRecord`).

A worker is given a job (:class:`Job`: the campaign's base scenario, dispersions,
controllers and models, pickled with each batch) and run ids (:func:`fly_batch`); every
run reads back the values it flew (:func:`applied`), so that no dispersion is silently
dropped. The ``nominal`` flight of a run (its attitude, the reference of
``rmse_vs_disturbance_free_deg``) is kept in a small per-process cache.

A stored run flies again with its full history through :func:`replay_run` (a
:class:`Replay`, compared metric by metric with the record): ``uamgpr campaign replay``
and the flight reports of ``uamgpr campaign report --html`` share it.
"""

from __future__ import annotations


import pickle
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .. import _core
from ..errors import ParameterError
from ..learn.controllers import controller_flight
from ..learn.gp import GaussianProcess
from ..sim.flight import DEFAULT_MAX_SAMPLES, SimulationResult, simulate
from ..sim.flight import simulate_raw as _simulate_raw
from ..sim.metrics import reduced_metrics, reduction
from ..sim.scenario import Scenario
from .spec import parse_path, read_path

__all__ = [
    "Draws",
    "Job",
    "Replay",
    "Replays",
    "RunRecord",
    "applied",
    "fly_batch",
    "fly_metrics",
    "fly_run",
    "nominal_attitude",
    "reduced_metrics",
    "reduction",
    "replay_run",
]


class Draws(Protocol):
    """What a worker asks of a campaign (:class:`uamgpr.campaign.Campaign` is one)."""

    def run_seed(self, run_id: int) -> int: ...
    def draw(self, run_id: int) -> dict[str, Any]: ...
    def scenario(self, values: dict[str, Any]) -> Scenario: ...


class Job(Protocol):
    """What a worker needs to fly runs (``uamgpr.campaign.campaign.Job`` is one)."""

    @property
    def controllers(self) -> tuple[str, ...]: ...
    @property
    def models(self) -> tuple[GaussianProcess, ...] | None: ...
    @property
    def structure_models(self) -> tuple[GaussianProcess, ...] | None: ...
    def campaign(self) -> Draws: ...


@dataclass(frozen=True)
class RunRecord:
    """One run: its id and seed, the dispersed values as read back from the scenario
    flown, ``status`` ("ok" when every controller flew, else "failed"), the first error,
    and per controller its metrics (axis → metric → value) or its error."""

    run_id: int
    seed: int
    status: str
    error: str
    values: dict[str, Any]
    results: dict[str, dict[str, Any]]


_NOMINAL_CACHE: OrderedDict[bytes, Any] = OrderedDict()
#: Guards this process's caches (the nominal attitudes and the estimators) across threads.
_CACHE_LOCK = threading.Lock()


def nominal_attitude(scenario: Scenario) -> Any:
    """The attitude (n, 3) of the nominal flight of ``scenario``, from this process's
    cache when that nominal scenario was flown here before."""
    fly, _ = controller_flight("nominal", scenario)
    key = pickle.dumps(fly, protocol=5)
    with _CACHE_LOCK:
        hit = _NOMINAL_CACHE.get(key)
        if hit is not None:
            _NOMINAL_CACHE.move_to_end(key)
            return hit
    euler = np.ascontiguousarray(simulate(fly).euler)
    with _CACHE_LOCK:
        _NOMINAL_CACHE[key] = euler
        while len(_NOMINAL_CACHE) > 8:
            _NOMINAL_CACHE.popitem(last=False)
    return euler



def fly_metrics(
    scenario: Scenario, estimator: _core.Estimator | None, nominal_euler: Any | None
) -> dict[str, dict[str, float]]:
    """Fly ``scenario`` with the metrics reduced in the core (no history kept)."""
    raw = _simulate_raw(scenario, estimator, DEFAULT_MAX_SAMPLES, reduction(scenario, nominal_euler))
    return reduced_metrics(scenario, raw["reduced"], estimator is not None)


# (id of the job, controller, control rate, vehicle model) -> (the job, its estimator): the
# entry keeps the job alive, so its id is not reused while the entry stands.
_ESTIMATORS: OrderedDict[tuple[int, str, float, bytes], tuple[Job, _core.Estimator | None]] = OrderedDict()


def _fly_controller(job: Job, name: str, scenario: Scenario, nominal_euler: Any | None) -> dict[str, dict[str, float]]:
    if name == "nominal":
        fly, estimator = controller_flight(name, scenario)
        return fly_metrics(fly, estimator, nominal_euler)
    # The estimator depends on the job's models, the controller, the autopilot's vehicle
    # model and the control rate, nothing else of the run: built once per job in this
    # process (building it copies the models, which costs more than a GPR flight), and
    # each flight starts from its configuration.
    key = (id(job), name, scenario.rate_hz, pickle.dumps(scenario.vehicle, protocol=5))
    with _CACHE_LOCK:
        entry = _ESTIMATORS.get(key)
    if entry is not None and entry[0] is job:
        estimator = entry[1]
    else:
        fly, estimator = controller_flight(
            name, scenario, job.models, with_variance=False, structure_models=job.structure_models
        )
        if fly is not scenario:
            raise AssertionError(f"{name} flies another scenario than the run's")  # pragma: no cover
        with _CACHE_LOCK:
            _ESTIMATORS[key] = (job, estimator)
            while len(_ESTIMATORS) > 16:
                _ESTIMATORS.popitem(last=False)
    return fly_metrics(scenario, estimator, nominal_euler)


def applied(scenario: Scenario, values: dict[str, Any]) -> dict[str, Any]:
    """The values read back from ``scenario``; a ParameterError if one is not what was
    intended."""
    applied = {}
    for path, intended in values.items():
        try:
            got = read_path(scenario, parse_path(path))
        except (KeyError, IndexError, AttributeError, TypeError):
            raise ParameterError(path, "cannot be read back from the scenario flown") from None
        if isinstance(got, (np.floating, np.integer)):
            got = got.item()
        if got != intended or type(got) is not type(intended):
            raise ParameterError(path, f"was not applied: intended {intended!r}, the scenario flown has {got!r}")
        applied[path] = got
    return applied


def fly_run(job: Job, campaign: Draws, run_id: int) -> RunRecord:
    """Fly run ``run_id`` with every controller (see the module docs)."""
    seed = campaign.run_seed(run_id)
    values = campaign.draw(run_id)
    results: dict[str, dict[str, Any]] = {}
    try:
        scenario = campaign.scenario(values)
        values = applied(scenario, values)
    except Exception as e:  # noqa: BLE001 - a run that cannot be built is recorded as failed
        error = f"scenario: {e}"
        return RunRecord(run_id, seed, "failed", error, values, {c: {"error": error} for c in job.controllers})
    nominal: Any | None = None
    first_error = ""
    for name in job.controllers:
        try:
            if name != "nominal" and nominal is None:
                nominal = nominal_attitude(scenario)
            results[name] = {"metrics": _fly_controller(job, name, scenario, None if name == "nominal" else nominal)}
        except Exception as e:  # noqa: BLE001 - a run that raises is recorded, the campaign goes on
            text = f"{type(e).__name__}: {e}"
            results[name] = {"error": text}
            first_error = first_error or f"{name}: {text}"
    return RunRecord(run_id, seed, "failed" if first_error else "ok", first_error, values, results)


_CAMPAIGNS: dict[int, tuple[Job, Draws]] = {}


def fly_batch(job: Job, run_ids: Sequence[int]) -> list[RunRecord]:
    """Fly the runs ``run_ids`` of ``job`` (the task a worker is given)."""
    cached = _CAMPAIGNS.get(id(job))
    if cached is None or cached[0] is not job:
        campaign = job.campaign()
        _CAMPAIGNS.clear()
        _CAMPAIGNS[id(job)] = (job, campaign)
    else:
        campaign = cached[1]
    return [fly_run(job, campaign, k) for k in run_ids]


# ---------------------------------------------------------------------- replay


class Replays(Protocol):
    """What :func:`replay_run` asks of a campaign (:class:`uamgpr.campaign.Campaign` is one)."""

    @property
    def controllers(self) -> tuple[str, ...]: ...
    def replay(
        self, record: RunRecord, controller: str, models: Sequence[GaussianProcess] | None,
        structure_models: Sequence[GaussianProcess] | None = None,
    ) -> tuple[SimulationResult, dict[str, dict[str, float]]]: ...  # fmt: skip


@dataclass(frozen=True)
class Replay:
    """Run ``record`` flown again with ``controller``: its full history (``result``) and
    its metrics computed as the campaign computed them (``metrics``)."""

    record: RunRecord
    controller: str
    result: SimulationResult
    metrics: dict[str, dict[str, float]]

    @property
    def recorded(self) -> dict[str, dict[str, float]] | None:
        """The metrics the campaign recorded for this controller (axis → metric → value);
        None when it recorded the run as failed."""
        metrics: dict[str, dict[str, float]] | None = self.record.results.get(self.controller, {}).get("metrics")
        return metrics

    def differences(self) -> list[str]:
        """``AXIS.METRIC`` of every metric whose replayed value is not the recorded one bit
        for bit (or is on one side only), in the record's order; [] when they are identical
        or when the record is a failure (nothing to compare)."""
        recorded = self.recorded
        if recorded is None:
            return []
        keys = [(a, k) for a in recorded for k in recorded[a]]
        keys += [(a, k) for a in self.metrics for k in self.metrics[a] if (a, k) not in keys]
        missing = object()
        return [f"{a}.{k}" for a, k in keys
                if recorded.get(a, {}).get(k, missing) != self.metrics.get(a, {}).get(k, missing)]  # fmt: skip


def replay_run(
    campaign: Replays, record: RunRecord, controller: str, models: Sequence[GaussianProcess] | None,
    structure_models: Sequence[GaussianProcess] | None = None,
) -> Replay:  # fmt: skip
    """Fly the stored run ``record`` again with ``controller`` (one of the campaign's; a
    ParameterError naming ``--controller`` otherwise), with the campaign's ``models``
    (``gpr``, ``online``) and ``structure_models`` (``hybrid``, ``hybrid_indi``)."""
    if controller not in campaign.controllers:
        raise ParameterError("--controller", f"must be one of this campaign's {', '.join(campaign.controllers)}, got {controller!r}")
    result, metrics = campaign.replay(record, controller, models, structure_models)
    return Replay(record, controller, result, metrics)
