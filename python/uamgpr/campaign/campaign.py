"""Monte Carlo campaigns: dispersed flights by the thousand, resumable and replayable.

A campaign is a specification (TOML, :meth:`Campaign.from_toml`; ``uamgpr campaign
example`` prints one): a base scenario, the controllers to compare, the number of runs,
a master seed and dispersions. Each dispersion draws one scalar of the scenario's TOML
document, addressed by a path such as ``disturbance.inertia_error[0]``,
``vehicle.mass``, ``wind.north``, ``gusts[0].amplitude[1]``, ``sensors.seed`` or
``events[0].rotor``, in the scenario file's units (SI, radians; sensors in data-sheet
units), from ``uniform`` (low, high), ``normal`` (mean, std), ``truncnormal`` (mean,
std, low, high), ``choice`` (values, optional weights) or ``seed`` (a whole number in
0 … 2⁶³ − 1, for the noise seeds of turbulence and sensors).

Seeds: run k's seed is drawn from ``numpy.random.SeedSequence(seed, spawn_key=(k,))``
and dispersion j of run k from ``SeedSequence(run_seed, spawn_key=(j,))``: run k is the
same whatever the number of workers, the order in which runs finish, or the runs before
it; adding a dispersion leaves the others' draws as they were.

Every run flies the scenario with its drawn values; what is recorded is read back from
the :class:`~uamgpr.simulation.Scenario` object flown (a value that does not read back
equal fails the run, so no dispersion is silently dropped). Metrics per controller and
axis are those of :func:`uamgpr.metrics.flight_metrics`, reduced in the core while
flying (``_core.simulate(reduce=...)``: compensated sums, maxima and counts per
sample), so that no history is kept and memory does not grow with the campaign. The
``nominal`` flight (the scenario without disturbance or model error, as in
:mod:`uamgpr.reproduce`) is the reference of ``rmse_vs_nominal_deg``; its attitude is
flown once per distinct nominal scenario and worker and kept in a small cache. The
GPR flies with the posterior mean only (its variance is no metric).

Store: one SQLite file (``DIR/campaign.sqlite``, standard library), one transaction per
finished run, write-ahead log. A run is either stored whole or not at all, so a
campaign killed at any moment (``kill -9``) resumes with the same ``--out``: the runs
stored are kept, the others flown, none twice (the run id is the primary key). The
specification that identifies the campaign (everything but the number of runs, with
the base scenario and model files resolved) is stored in it; another specification is
refused. Why SQLite rather than Parquet parts: appends of one small record with
atomic commit and crash recovery are what it does, with no extra dependency; the table
is exported to CSV or Parquet on demand (:func:`load_table`).
"""

from __future__ import annotations

import copy
import csv
import hashlib
import importlib
import io
import json
import math
import os
import pickle
import re
import sqlite3
import statistics
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from . import _core, scenarios
from ._io import atomic_write
from .errors import ParameterError
from .gp import GaussianProcess
from .metrics import AXES
from .reproduce import CAMPAIGN_CONTROLLERS, MODEL_CONTROLLERS, controller_flight
from .simulation import (
    DEFAULT_MAX_SAMPLES,
    RotorFault,
    Scenario,
    SimulationResult,
    _line_of,
    _scenario_from_dict,
    _simulate_raw,
    simulate,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "DISTRIBUTIONS",
    "EXAMPLE_SPEC",
    "METRICS",
    "Campaign",
    "CampaignTable",
    "Dispersion",
    "RunRecord",
    "Store",
    "load_table",
]

#: Distributions a dispersion may draw from, with their parameters.
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncnormal": ("mean", "std", "low", "high"),
    "choice": ("values", "weights"),
    "seed": (),
}
#: Metrics recorded per controller and axis (see :mod:`uamgpr.metrics`); estimate RMSEs
#: only for controllers with an estimator, RMSE vs nominal for all but ``nominal``.
METRICS = (
    "steady_state_error_deg", "peak_error_deg", "rmse_vs_command_deg", "rmse_vs_nominal_deg",
    "estimate_rmse_degs2", "estimate_rmse_first_s_degs2", "time_above_1deg_s", "control_effort_nm",
    "saturation_fraction",
)  # fmt: skip
STORE_NAME = "campaign.sqlite"
MODELS_DIR = "models"
_FORMAT = 1
_MAX_RUNS = 10_000_000
_MAX_SEED = 2**63 - 1
_SPEC_KEYS = ("name", "description", "runs", "seed", "scenario", "controllers", "models", "dispersions", "report")
_PATH_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]|(\.)")


EXAMPLE_SPEC = """\
# A Monte Carlo campaign (uamgpr campaign run THIS.toml --out DIR).
# Case 1 of the paper (step (10, 10, 0) deg against d = (50, 50, 0) deg/s²), with the
# plant's inertia, the disturbance and the step dispersed; three controllers compared
# on the same dispersed runs.
name = "case1-dispersed"
description = "Case 1 with inertia, disturbance and command dispersed"
runs = 200                       # uamgpr campaign run --runs N overrides this
seed = 2026                      # master seed: run k is the same with any number of workers
scenario = "case1"               # a named scenario (uamgpr scenarios) or a scenario file, FILE.toml
controllers = ["baseline", "observer", "gpr"]

[models]                         # the GP models of gpr: trained once for the campaign ...
seed = 0                         # ... on the base scenario's disturbance, with this seed
# files = ["roll.json", "pitch.json", "yaw.json"]   # or flown from model files instead

[report]
metric = "roll.peak_error_deg"   # ranks the worst runs and is plotted against each dispersion

# Paths name a scalar of the scenario's TOML document (Scenario.to_toml), in its units:
# SI, angles in radians, disturbances in rad/s².
[[dispersions]]
path = "disturbance.inertia_error"    # the plant's inertia is (1 + e) times the model's
dist = "uniform"
low = -0.3
high = 0.3

[[dispersions]]
path = "disturbance.rate[0]"          # roll-rate disturbance, rad/s² (50 deg/s² = 0.873)
dist = "normal"
mean = 0.873
std = 0.1

[[dispersions]]
path = "steps[0].roll"                # the roll step, rad (5 to 15 deg, centred on 10)
dist = "truncnormal"
mean = 0.1745
std = 0.05
low = 0.0873
high = 0.2618

[[dispersions]]
path = "allocation"
dist = "choice"
values = ["saturation_aware", "pseudo_inverse"]
weights = [0.8, 0.2]
"""


# ---------------------------------------------------------------------- paths


def parse_path(text: str) -> tuple[str | int, ...]:
    """``"gusts[0].amplitude[1]"`` → ``("gusts", 0, "amplitude", 1)``; a ParameterError
    (field ``path``) if it is not a dotted path of names and ``[index]``."""
    tokens: list[str | int] = []
    pos = 0
    expect_name = True
    while pos < len(text):
        m = _PATH_TOKEN.match(text, pos)
        if m is None:
            break
        name, index, dot = m.groups()
        if name is not None:
            if not expect_name:
                break
            tokens.append(name)
            expect_name = False
        elif index is not None:
            if expect_name:
                break
            tokens.append(int(index))
        else:
            if expect_name:
                break
            expect_name = True
        pos = m.end()
    if pos != len(text) or expect_name or not tokens or not isinstance(tokens[0], str):
        raise ParameterError("path", f"must be a dotted path of keys and [index], like 'vehicle.inertia[0]', got {text!r}")
    return tuple(tokens)


def _get(container: Any, token: str | int) -> Any:
    if isinstance(token, int):
        return container[token]
    if isinstance(container, dict):
        return container[token]
    return getattr(container, token)


def read_path(obj: Any, path: Sequence[str | int]) -> Any:
    """The value at ``path`` in a scenario document or in a Scenario object (KeyError,
    IndexError, AttributeError or TypeError when it is not there)."""
    for token in path:
        obj = _get(obj, token)
    return obj


def _set_path(doc: Any, path: Sequence[str | int], value: Any) -> None:
    parent = read_path(doc, path[:-1])
    parent[path[-1]] = value


def _describe_value(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return f"an array of {len(value)}"
    return type(value).__name__


# ---------------------------------------------------------------------- dispersions


_NORMAL = statistics.NormalDist()


@dataclass(frozen=True)
class Dispersion:
    """One dispersed scalar: ``path`` into the scenario document, ``dist`` one of
    :data:`DISTRIBUTIONS`, and its parameters (``values``/``weights`` for choice)."""

    path: str
    dist: str
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    values: tuple[Any, ...] | None = None
    weights: tuple[float, ...] | None = None

    @property
    def tokens(self) -> tuple[str | int, ...]:
        return parse_path(self.path)

    def draw(self, rng: np.random.Generator) -> Any:
        """One value from ``rng`` (a Python float, int or str)."""
        if self.dist == "uniform":
            assert self.low is not None and self.high is not None
            return float(rng.uniform(self.low, self.high))
        if self.dist == "normal":
            assert self.mean is not None and self.std is not None
            return float(rng.normal(self.mean, self.std))
        if self.dist == "truncnormal":
            assert self.mean is not None and self.std is not None and self.low is not None and self.high is not None
            return _truncnormal(rng.random(), self.mean, self.std, self.low, self.high)
        if self.dist == "choice":
            assert self.values is not None
            if self.weights is None:
                k = int(rng.integers(len(self.values)))
            else:
                w = np.asarray(self.weights, dtype=np.float64)
                k = int(rng.choice(len(self.values), p=w / w.sum()))
            return self.values[k]
        return int(rng.integers(0, _MAX_SEED, dtype=np.int64, endpoint=True))


def _truncnormal(u: float, mean: float, std: float, low: float, high: float) -> float:
    """The inverse CDF of the normal (mean, std) truncated to [low, high] at u ∈ [0, 1),
    computed on the side of the mean where the tail probabilities keep their precision."""
    a, b = (low - mean) / std, (high - mean) / std
    if a > 0:  # both bounds above the mean: mirror, so that the CDF values are small
        return mean - std * _truncnormal_std(1.0 - u, -b, -a)
    return mean + std * _truncnormal_std(u, a, b)


def _truncnormal_std(u: float, a: float, b: float) -> float:
    pa, pb = _NORMAL.cdf(a), _NORMAL.cdf(b)
    p = pa + u * (pb - pa)
    p = min(max(p, math.nextafter(0.0, 1.0)), math.nextafter(1.0, 0.0))
    return min(max(_NORMAL.inv_cdf(p), a), b)


# ---------------------------------------------------------------------- specification


@dataclass(frozen=True)
class _Where:
    """Names a spec key with its line, as the scenario TOML does."""

    text: str
    origin: str

    def __call__(self, path: Sequence[str | int]) -> str:
        dotted = ".".join(f"[{p}]" if isinstance(p, int) else str(p) for p in path).replace(".[", "[")
        line = _line_of(self.text, path) if self.text else None
        return f"{dotted} ({self.origin}, line {line})" if line else f"{dotted} ({self.origin})"


def _real(where: _Where, path: list[str | int], value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(where(path), f"must be a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise ParameterError(where(path), "is NaN or infinite")
    return float(value)


def _whole_number(where: _Where, path: list[str | int], value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(where(path), f"must be a whole number, got {type(value).__name__}")
    if not low <= value <= high:
        raise ParameterError(where(path), f"must be within {low}..{high}, got {value}")
    return value


def _dispersion(where: _Where, k: int, raw: Any, base_doc: dict[str, Any]) -> Dispersion:
    here: list[str | int] = ["dispersions", k]
    if not isinstance(raw, dict):
        raise ParameterError(where(here), f"must be a table [[dispersions]], got {type(raw).__name__}")
    if "path" not in raw:
        raise ParameterError(where(here), "needs a path (the scenario key to disperse, like 'vehicle.mass')")
    if "dist" not in raw:
        raise ParameterError(where(here), f"needs a dist, one of {', '.join(DISTRIBUTIONS)}")
    dist = raw["dist"]
    if dist not in DISTRIBUTIONS:
        raise ParameterError(where([*here, "dist"]), f"must be one of {', '.join(DISTRIBUTIONS)}, got {dist!r}")
    allowed = ("path", "dist", *DISTRIBUTIONS[dist])
    for key in raw:
        if key not in allowed:
            raise ParameterError(where([*here, key]), f"is not a parameter of {dist}; it takes {', '.join(allowed)}")
    if not isinstance(raw["path"], str):
        raise ParameterError(where([*here, "path"]), f"must be a string, got {type(raw['path']).__name__}")
    try:
        tokens = parse_path(raw["path"])
    except ParameterError as e:
        raise ParameterError(where([*here, "path"]), e.problem) from None
    if tokens[-1] in ("kind", "name", "description"):
        raise ParameterError(where([*here, "path"]), f"{raw['path']!r} is not a quantity that can be dispersed")
    try:
        base = read_path(base_doc, tokens)
    except (KeyError, IndexError, AttributeError, TypeError):
        raise ParameterError(
            where([*here, "path"]),
            f"{raw['path']!r} is not in the base scenario (a key of its TOML document, Scenario.to_toml; "
            f"a table such as [wind] must be in the base scenario to disperse its values)",
        ) from None
    if isinstance(base, (dict, list)):
        raise ParameterError(
            where([*here, "path"]), f"{raw['path']!r} is {_describe_value(base)}, not a scalar: address one element, like {raw['path']}[0]"
        )
    for name in DISTRIBUTIONS[dist]:
        if name not in raw and name != "weights":
            raise ParameterError(where(here), f"{dist} needs {name}")
    is_int = isinstance(base, int) and not isinstance(base, bool)
    is_real = isinstance(base, float)
    if dist in ("uniform", "normal", "truncnormal") and not is_real:
        raise ParameterError(
            where([*here, "dist"]), f"{dist} draws real numbers; {raw['path']!r} is {_describe_value(base)} (use choice)"
        )
    if dist == "seed" and not is_int:
        raise ParameterError(where([*here, "dist"]), f"seed draws whole numbers; {raw['path']!r} is {_describe_value(base)}")
    p: dict[str, Any] = {}
    for name in ("low", "high", "mean", "std"):
        if name in raw:
            p[name] = _real(where, [*here, name], raw[name])
    if "std" in p and p["std"] <= 0:
        raise ParameterError(where([*here, "std"]), f"must be > 0, got {p['std']!r}")
    if "low" in p and p["high"] <= p["low"]:
        raise ParameterError(where([*here, "high"]), f"must be greater than low ({p['low']!r}), got {p['high']!r}")
    if dist == "truncnormal":
        a, b = (p["low"] - p["mean"]) / p["std"], (p["high"] - p["mean"]) / p["std"]
        mass = _NORMAL.cdf(-a) - _NORMAL.cdf(-b) if a > 0 else _NORMAL.cdf(b) - _NORMAL.cdf(a)
        if not mass > 1e-12:
            raise ParameterError(where(here), f"low..high holds a probability of {mass:.3g} of the normal: move them nearer the mean")
    if dist == "choice":
        values = raw["values"]
        if not isinstance(values, list) or not values:
            raise ParameterError(where([*here, "values"]), "must be a non-empty array")
        for i, v in enumerate(values):
            ok = (isinstance(v, str) and isinstance(base, str)) or (
                not isinstance(v, bool) and (isinstance(v, int) if is_int else isinstance(v, (int, float)) and is_real)
            )
            if not ok:
                raise ParameterError(
                    where([*here, "values"]), f"[{i}] is {_describe_value(v)}; {raw['path']!r} is {_describe_value(base)}"
                )
            if isinstance(v, float) and not math.isfinite(v):
                raise ParameterError(where([*here, "values"]), f"[{i}] is NaN or infinite")
        p["values"] = tuple(float(v) if is_real else v for v in values)
        if "weights" in raw:
            w = raw["weights"]
            if not isinstance(w, list) or len(w) != len(values):
                raise ParameterError(where([*here, "weights"]), f"must be an array of {len(values)} numbers (one per value)")
            weights = tuple(_real(where, [*here, "weights"], x) for x in w)
            if min(weights) < 0 or not sum(weights) > 0:
                raise ParameterError(where([*here, "weights"]), "must not be negative and must not all be zero")
            p["weights"] = weights
    return Dispersion(path=raw["path"], dist=dist, **p)


@dataclass(frozen=True)
class ModelSource:
    """Where the GP models of the model controllers come from: trained with ``seed`` on
    the base scenario's disturbance, or loaded from ``files`` (roll, pitch, yaw)."""

    seed: int | None = 0
    files: tuple[str, str, str] | None = None
    sha256: tuple[str, str, str] | None = None


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass(frozen=True)
class Campaign:
    """A campaign specification, checked (build it with :meth:`from_toml`).

    ``run(out=DIR, executor=...)`` flies it; ``plan()`` draws the run table without
    flying (a dry run); :meth:`replay` flies one run again."""

    name: str
    runs: int
    seed: int
    base: Scenario
    controllers: tuple[str, ...]
    dispersions: tuple[Dispersion, ...]
    models: ModelSource | None = None
    description: str = ""
    report_metric: str = "roll.peak_error_deg"
    spec_text: str = field(default="", repr=False, compare=False)
    spec_dir: str = field(default=".", repr=False, compare=False)

    # ------------------------------------------------------------------ building

    @classmethod
    def from_toml(cls, source: str | os.PathLike[str], *, runs: int | None = None) -> Campaign:
        """A campaign from a TOML file path or TOML text. Unknown keys, wrong types,
        impossible distribution parameters, a dispersed key the base scenario does not
        have, a controller whose model files are missing: a :class:`ParameterError`
        naming the key and its line, before anything flies. ``runs`` overrides the
        specification's number of runs."""
        if isinstance(source, str) and ("\n" in source or "=" in source):
            text, origin, spec_dir = source, "<toml>", Path.cwd()
        else:
            p = Path(source)
            if not p.is_file():
                raise ParameterError(str(p), "is not a readable campaign file")
            if p.stat().st_size > 4 * 2**20:
                raise ParameterError(str(p), "is larger than 4 MiB: not a campaign file")
            text, origin, spec_dir = p.read_text(encoding="utf-8"), str(p), p.resolve().parent
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ParameterError(origin, f"is not valid TOML: {e}") from None
        return cls._from_doc(doc, _Where(text, origin), spec_dir, text, runs)

    @classmethod
    def _from_doc(cls, doc: dict[str, Any], where: _Where, spec_dir: Path, text: str, runs: int | None,
                  stored: dict[str, Any] | None = None) -> Campaign:  # fmt: skip
        """``stored``: a store's identity, whose base scenario and models stand for the
        spec's files (which may have moved or changed since)."""
        for key in doc:
            if key not in _SPEC_KEYS:
                raise ParameterError(where([key]), f"is not a known key; known keys: {', '.join(_SPEC_KEYS)}")
        for key in ("runs", "seed", "scenario", "controllers"):
            if key not in doc:
                raise ParameterError(f"{key} ({where.origin})", "is missing: a campaign needs runs, seed, scenario and controllers")
        name = doc.get("name", "campaign")
        description = doc.get("description", "")
        for key, value in (("name", name), ("description", description)):
            if not isinstance(value, str):
                raise ParameterError(where([key]), f"must be a string, got {type(value).__name__}")
        n = _whole_number(where, ["runs"], doc["runs"], 1, _MAX_RUNS)
        if runs is not None:
            if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= _MAX_RUNS:
                raise ParameterError("runs", f"must be a whole number within 1..{_MAX_RUNS}, got {runs!r}")
            n = runs
        seed = _whole_number(where, ["seed"], doc["seed"], 0, _MAX_SEED)
        if stored is not None:
            base = _scenario_from_dict(tomllib.loads(stored["base_scenario"]), "", "the stored base scenario")
        else:
            base = _base_scenario(where, doc["scenario"], spec_dir)
        ctrl = doc["controllers"]
        if not isinstance(ctrl, list) or not ctrl:
            raise ParameterError(
                where(["controllers"]), f"must be a non-empty array of {', '.join(CAMPAIGN_CONTROLLERS)}"
            )
        for c in ctrl:
            if c not in CAMPAIGN_CONTROLLERS:
                raise ParameterError(where(["controllers"]), f"has {c!r}; choose from {', '.join(CAMPAIGN_CONTROLLERS)}")
        if len(set(ctrl)) != len(ctrl):
            raise ParameterError(where(["controllers"]), "names a controller twice")
        models = None
        if any(c in MODEL_CONTROLLERS for c in ctrl) or "models" in doc:
            if stored is not None and stored.get("models") is not None:
                m = stored["models"]
                models = ModelSource(seed=m["seed"], sha256=None if m["sha256"] is None else tuple(m["sha256"]))
            else:
                models = _model_source(where, doc.get("models", {}), spec_dir)
        raw_disp = doc.get("dispersions", [])
        if not isinstance(raw_disp, list):
            raise ParameterError(where(["dispersions"]), "must be an array of tables [[dispersions]]")
        base_doc = base.to_dict()
        dispersions = tuple(_dispersion(where, k, d, base_doc) for k, d in enumerate(raw_disp))
        seen: set[str] = set()
        for k, d in enumerate(dispersions):
            key = ".".join(map(str, d.tokens))
            if key in seen:
                raise ParameterError(where(["dispersions", k, "path"]), f"{d.path!r} is dispersed twice")
            seen.add(key)
        report = doc.get("report", {})
        if not isinstance(report, dict):
            raise ParameterError(where(["report"]), "must be a table")
        for key in report:
            if key != "metric":
                raise ParameterError(where(["report", key]), "is not a known key; known keys: metric")
        metric = report.get("metric", "roll.peak_error_deg")
        axis, _, m = metric.partition(".") if isinstance(metric, str) else ("", "", "")
        if axis not in AXES or m not in METRICS:
            raise ParameterError(
                where(["report", "metric"]), f"must be AXIS.METRIC with AXIS in {', '.join(AXES)} and METRIC one of {', '.join(METRICS)}"
            )
        return cls(
            name=name, runs=n, seed=seed, base=base, controllers=tuple(ctrl), dispersions=dispersions,
            models=models, description=description, report_metric=metric, spec_text=text, spec_dir=str(spec_dir),
        )  # fmt: skip

    # ------------------------------------------------------------------ identity

    def identity(self) -> dict[str, Any]:
        """What makes two campaigns the same (every run identical): all of the
        specification but the number of runs, with the base scenario and model files
        resolved to their content."""
        models = None
        if self.models is not None:
            models = {"seed": self.models.seed, "sha256": list(self.models.sha256) if self.models.sha256 else None}
        return {
            "format": _FORMAT,
            "seed": self.seed,
            "base_scenario": self.base.to_toml(),
            "controllers": list(self.controllers),
            "models": models,
            "dispersions": [
                {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(d).items() if v is not None}
                for d in self.dispersions
            ],
        }

    # ------------------------------------------------------------------ drawing

    def run_seed(self, run_id: int) -> int:
        """Run ``run_id``'s seed (0 … 2⁶³ − 1), from the master seed and the run id only."""
        state = np.random.SeedSequence(self.seed, spawn_key=(run_id,)).generate_state(1, np.uint64)
        return int(state[0]) >> 1

    def draw(self, run_id: int) -> dict[str, Any]:
        """The dispersed values of run ``run_id`` by path (intended values)."""
        run_seed = self.run_seed(run_id)
        return {
            d.path: d.draw(np.random.default_rng(np.random.SeedSequence(run_seed, spawn_key=(j,))))
            for j, d in enumerate(self.dispersions)
        }

    def scenario(self, values: dict[str, Any]) -> Scenario:
        """The base scenario with ``values`` (path → value) applied, validated as a
        scenario file is (a ParameterError names the dispersed key)."""
        doc = copy.deepcopy(self.base.to_dict())
        for path, value in values.items():
            _set_path(doc, parse_path(path), value)
        return _scenario_from_dict(doc, "", "dispersed")

    def plan(self, run_ids: Iterable[int] | None = None) -> CampaignTable:
        """The dry run: one row per run with its seed, its intended values, and whether
        the scenario they make is valid (``status`` ok or invalid, with the error)."""
        ids = range(self.runs) if run_ids is None else run_ids
        paths = [d.path for d in self.dispersions]
        rows = []
        for k in ids:
            values = self.draw(k)
            try:
                self.scenario(values)
                status, error = "ok", ""
            except ParameterError as e:
                status, error = "invalid", str(e)
            rows.append((k, self.run_seed(k), status, error, *(values[p] for p in paths)))
        return CampaignTable(("run_id", "seed", "status", "error", *paths), rows)

    # ------------------------------------------------------------------ flying

    def run(
        self,
        out: str | os.PathLike[str] | None = None,
        *,
        executor: Executor | None = None,
        workers: int = 1,
        pool: str = "threads",
        batch: int | None = None,
        retry_failed: bool = False,
        progress: bool | None = None,
        log: Callable[[str], None] | None = None,
    ) -> CampaignTable:
        """Fly every run not yet stored in ``out`` (created; None: in memory only) and
        return the table of all stored runs. ``executor``: any
        :class:`concurrent.futures.Executor` (a Dask ``Client.get_executor()`` too);
        without one, a local pool of ``workers`` threads or processes (``pool``).
        ``retry_failed`` flies the failed runs again. ``progress``: a progress bar on
        stderr (default: when stderr is a terminal)."""
        say = log or (lambda _m: None)
        store = Store.open(out, self)
        try:
            models = self._models(store, say)
            job = _Job(self.base.to_dict(), self.dispersions, self.controllers, models, self.seed)
            if retry_failed:
                store.delete_failed()
            todo = [k for k in range(self.runs) if k not in store.run_ids()]
            if todo:
                own = executor is None
                ex = executor if executor is not None else _local_pool(pool, workers)
                try:
                    self._fly(store, ex, job, todo, workers, batch, progress)
                finally:
                    if own:
                        ex.shutdown(wait=True, cancel_futures=True)
            return store.table(self)
        finally:
            store.close()

    def _models(self, store: Store, say: Callable[[str], None]) -> tuple[GaussianProcess, ...] | None:
        if self.models is None:
            return None
        stored = store.load_models()
        if stored is not None:
            return stored
        if self.models.files is not None:
            loaded = tuple(GaussianProcess.load(f) for f in self.models.files)
        else:
            from .data import paper_dataset
            from .reproduce import train_models

            seed = self.models.seed or 0
            say(f"training 3 GPs on {self.base.name}'s disturbance (seed {seed}, N = 50)")
            dataset = paper_dataset(self.base.disturbance, seed=seed, control_rate_hz=self.base.rate_hz)
            loaded = train_models(dataset, seed=seed)
        store.save_models(loaded)
        return loaded

    def _fly(self, store: Store, ex: Executor, job: _Job, todo: list[int], workers: int, batch: int | None,
             progress: bool | None) -> None:  # fmt: skip
        size = batch or max(1, min(64, len(todo) // (8 * max(1, workers)) or 1))
        chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
        in_flight_max = max(4, 4 * max(1, workers))
        bar = _progress_bar(len(todo), self.name, progress)
        failed = 0
        pending: set[Future[list[RunRecord]]] = set()
        it = iter(chunks)
        try:
            while True:
                while len(pending) < in_flight_max:
                    chunk = next(it, None)
                    if chunk is None:
                        break
                    pending.add(ex.submit(fly_batch, job, chunk))
                if not pending:
                    break
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    for rec in fut.result():
                        store.append(rec)
                        failed += rec.status != "ok"
                        if bar is not None:
                            bar.update(1)
                            bar.set_postfix(failed=failed, refresh=False)
        finally:
            for fut in pending:
                fut.cancel()
            if bar is not None:
                bar.close()

    # ------------------------------------------------------------------ replay

    def replay(
        self, record: RunRecord, controller: str, models: Sequence[GaussianProcess] | None
    ) -> tuple[SimulationResult, dict[str, dict[str, float]]]:
        """Fly run ``record`` again with ``controller``: its full history and metrics
        (equal to the recorded ones bit for bit when nothing changed)."""
        if controller not in self.controllers:
            raise ParameterError("--controller", f"must be one of this campaign's {', '.join(self.controllers)}, got {controller!r}")
        scenario = self.scenario(record.values)
        _applied(scenario, record.values)
        nominal = None if controller == "nominal" else _nominal_euler(scenario)
        fly, estimator = controller_flight(controller, scenario, models, with_variance=False)
        metrics = fly_metrics(fly, estimator, nominal)
        return simulate(fly, estimator), metrics


def _base_scenario(where: _Where, value: Any, spec_dir: Path) -> Scenario:
    if not isinstance(value, str):
        raise ParameterError(where(["scenario"]), "must be a named scenario or a scenario file FILE.toml")
    if value.lower().endswith(".toml"):
        path = Path(value) if Path(value).is_absolute() else spec_dir / value
        if not path.is_file():
            raise ParameterError(where(["scenario"]), f"{value!r} is not a readable scenario file (looked for {path})")
        return Scenario.from_toml(path)
    try:
        return scenarios.get(value)
    except (KeyError, ParameterError):
        raise ParameterError(
            where(["scenario"]), f"{value!r} is neither a named scenario ({', '.join(scenarios.names())}) nor a FILE.toml"
        ) from None


def _model_source(where: _Where, raw: Any, spec_dir: Path) -> ModelSource:
    if not isinstance(raw, dict):
        raise ParameterError(where(["models"]), "must be a table [models] with seed or files")
    for key in raw:
        if key not in ("seed", "files"):
            raise ParameterError(where(["models", key]), "is not a known key; known keys: files, seed")
    if "files" in raw:
        if "seed" in raw:
            raise ParameterError(where(["models", "seed"]), "and files exclude each other: train (seed) or load (files)")
        files = raw["files"]
        if not isinstance(files, list) or len(files) != 3 or not all(isinstance(f, str) for f in files):
            raise ParameterError(where(["models", "files"]), "must be 3 model files: roll, pitch, yaw (GaussianProcess.save)")
        paths = []
        for f in files:
            path = Path(f) if Path(f).is_absolute() else spec_dir / f
            if not path.is_file():
                raise ParameterError(where(["models", "files"]), f"{f!r} is missing (looked for {path})")
            try:
                GaussianProcess.load(path)
            except Exception as e:  # noqa: BLE001 - any unreadable model is the same input error
                raise ParameterError(where(["models", "files"]), f"{f!r} cannot be read: {e}") from None
            paths.append(str(path))
        return ModelSource(seed=None, files=(paths[0], paths[1], paths[2]),
                           sha256=tuple(_file_sha256(Path(p)) for p in paths))  # type: ignore[arg-type]  # fmt: skip
    seed = _whole_number(where, ["models", "seed"], raw.get("seed", 0), 0, 2**31 - 1)
    return ModelSource(seed=seed)


# ---------------------------------------------------------------------- workers


@dataclass(frozen=True)
class _Job:
    """What a worker needs to fly runs (pickled with each batch)."""

    base_doc: dict[str, Any]
    dispersions: tuple[Dispersion, ...]
    controllers: tuple[str, ...]
    models: tuple[GaussianProcess, ...] | None
    seed: int

    def campaign(self) -> Campaign:
        base = _scenario_from_dict(copy.deepcopy(self.base_doc), "", "base")
        return Campaign("worker", 1, self.seed, base, self.controllers, self.dispersions)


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
_NOMINAL_LOCK = threading.Lock()


def _nominal_euler(scenario: Scenario) -> Any:
    """The attitude (n, 3) of the nominal flight of ``scenario``, from this process's
    cache when that nominal scenario was flown here before."""
    fly, _ = controller_flight("nominal", scenario)
    key = pickle.dumps(fly, protocol=5)
    with _NOMINAL_LOCK:
        hit = _NOMINAL_CACHE.get(key)
        if hit is not None:
            _NOMINAL_CACHE.move_to_end(key)
            return hit
    euler = np.ascontiguousarray(simulate(fly).euler)
    with _NOMINAL_LOCK:
        _NOMINAL_CACHE[key] = euler
        while len(_NOMINAL_CACHE) > 8:
            _NOMINAL_CACHE.popitem(last=False)
    return euler


def reduction(scenario: Scenario, nominal_euler: Any | None) -> dict[str, Any]:
    """What the core reduces while flying ``scenario`` (``_core.simulate(reduce=...)``):
    the windows of :mod:`uamgpr.metrics` (the last second before each new step and the
    end; the first second after each step, left out of the peak error; the first
    second of the flight for the estimate error), the rotors the allocator knows to
    have failed and from when, and the nominal flight's attitude."""
    ends = [s.time for s in scenario.steps[1:]] + [scenario.duration]
    known = [(r, -math.inf) for r in scenario.failed_rotors]
    known += [(e.rotor, e.time + e.detection_delay) for e in scenario.events
              if isinstance(e, RotorFault) and e.effectiveness == 0.0]  # fmt: skip
    return {
        "windows": [(end - 1.0, end) for end in ends],
        "transients": [(s.time, s.time + 1.0) for s in scenario.steps],
        "first_end": 1.0,  # the first sample is at t = 0
        "known_failed": known,
        "nominal_euler": nominal_euler,
    }


def reduced_metrics(scenario: Scenario, reduced: dict[str, Any], estimator: bool) -> dict[str, dict[str, float]]:
    """The metrics of :func:`uamgpr.metrics.flight_metrics` (without the per-step lists)
    from the core's reduction of a flight (``tests/test_campaign.py`` checks them
    against ``flight_metrics`` on the full histories)."""
    n = reduced["samples"]
    dt = reduced["dt"] if n > 1 else 1.0 / scenario.rate_hz
    windows = reduced["window_mean_abs_error"]
    out: dict[str, dict[str, float]] = {}
    for i, axis in enumerate(AXES):
        m = {
            "steady_state_error_deg": float(max(w[i] for w in windows)),
            "rmse_vs_command_deg": math.sqrt(reduced["error_sq"][i] / n),
            "peak_error_deg": float(reduced["peak"][i]),
            "time_above_1deg_s": float(reduced["above"][i] * dt),
            "control_effort_nm": math.sqrt(reduced["moment_sq"][i] / n),
            "saturation_fraction": reduced["saturated"] / n,
        }
        if reduced["nominal_sq"] is not None:
            m["rmse_vs_nominal_deg"] = math.sqrt(reduced["nominal_sq"][i] / n)
        if estimator:
            m["estimate_rmse_degs2"] = math.sqrt(reduced["estimate_sq"][i] / n)
            m["estimate_rmse_first_s_degs2"] = math.sqrt(reduced["estimate_first_sq"][i] / reduced["first_samples"])
        out[axis] = m
    return out


def fly_metrics(
    scenario: Scenario, estimator: _core.Estimator | None, nominal_euler: Any | None
) -> dict[str, dict[str, float]]:
    """Fly ``scenario`` with the metrics reduced in the core (no history kept)."""
    raw = _simulate_raw(scenario, estimator, DEFAULT_MAX_SAMPLES, reduction(scenario, nominal_euler))
    return reduced_metrics(scenario, raw["reduced"], estimator is not None)


def _fly_controller(job: _Job, name: str, scenario: Scenario, nominal_euler: Any | None) -> dict[str, dict[str, float]]:
    fly, estimator = controller_flight(name, scenario, job.models, with_variance=False)
    return fly_metrics(fly, estimator, nominal_euler)


def _applied(scenario: Scenario, values: dict[str, Any]) -> dict[str, Any]:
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


def fly_run(job: _Job, campaign: Campaign, run_id: int) -> RunRecord:
    """Fly run ``run_id`` with every controller (see the module docs)."""
    seed = campaign.run_seed(run_id)
    values = campaign.draw(run_id)
    results: dict[str, dict[str, Any]] = {}
    try:
        scenario = campaign.scenario(values)
        values = _applied(scenario, values)
    except Exception as e:  # noqa: BLE001 - a run that cannot be built is recorded as failed
        error = f"scenario: {e}"
        return RunRecord(run_id, seed, "failed", error, values, {c: {"error": error} for c in job.controllers})
    nominal: Any | None = None
    first_error = ""
    for name in job.controllers:
        try:
            if name != "nominal" and nominal is None:
                nominal = _nominal_euler(scenario)
            results[name] = {"metrics": _fly_controller(job, name, scenario, None if name == "nominal" else nominal)}
        except Exception as e:  # noqa: BLE001 - a run that raises is recorded, the campaign goes on
            text = f"{type(e).__name__}: {e}"
            results[name] = {"error": text}
            first_error = first_error or f"{name}: {text}"
    return RunRecord(run_id, seed, "failed" if first_error else "ok", first_error, values, results)


_CAMPAIGNS: dict[int, tuple[_Job, Campaign]] = {}


def fly_batch(job: _Job, run_ids: Sequence[int]) -> list[RunRecord]:
    """Fly the runs ``run_ids`` of ``job`` (the task a worker is given)."""
    cached = _CAMPAIGNS.get(id(job))
    if cached is None or cached[0] is not job:
        campaign = job.campaign()
        _CAMPAIGNS.clear()
        _CAMPAIGNS[id(job)] = (job, campaign)
    else:
        campaign = cached[1]
    return [fly_run(job, campaign, k) for k in run_ids]


def _local_pool(pool: str, workers: int) -> Executor:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError("workers", f"must be a whole number >= 1, got {workers!r}")
    if pool == "threads":
        from concurrent.futures import ThreadPoolExecutor

        return ThreadPoolExecutor(max_workers=workers, thread_name_prefix="uamgpr-campaign")
    if pool == "processes":
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    raise ParameterError("pool", f"must be 'threads' or 'processes', got {pool!r}")


def _progress_bar(total: int, name: str, enabled: bool | None) -> Any:
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    tqdm = importlib.import_module("tqdm").tqdm
    return tqdm(total=total, desc=name, unit="run", file=sys.stderr, dynamic_ncols=True)


# ---------------------------------------------------------------------- store


class Store:
    """The campaign's SQLite store (module docs). ``Store.open(DIR, campaign)`` creates
    or reopens it, refusing another campaign's directory; ``Store.read(DIR)`` opens an
    existing one to read."""

    def __init__(self, conn: sqlite3.Connection, directory: Path | None) -> None:
        self.conn = conn
        self.directory = directory
        self._ids: set[int] | None = None
        self._models: tuple[GaussianProcess, ...] | None = None

    @staticmethod
    def _connect(path: str) -> sqlite3.Connection:
        conn = sqlite3.connect(path, isolation_level=None, check_same_thread=False, timeout=30.0)
        if path != ":memory:":
            conn.execute("PRAGMA journal_mode=WAL")
        # WAL with synchronous=NORMAL: a committed run survives the process being killed
        # (the log is written before commit returns); only a power cut may lose the last
        # commits, never corrupt the file.
        conn.execute("PRAGMA synchronous=NORMAL")
        return conn

    @classmethod
    def open(cls, out: str | os.PathLike[str] | None, campaign: Campaign) -> Store:
        directory = None if out is None else Path(out)
        if directory is not None:
            if directory.exists() and not directory.is_dir():
                raise ParameterError("--out", f"{os.fspath(directory)!r} is not a directory")
            directory.mkdir(parents=True, exist_ok=True)
        conn = cls._connect(":memory:" if directory is None else str(directory / STORE_NAME))
        store = cls(conn, directory)
        ident = json.dumps(campaign.identity(), sort_keys=True)
        conn.execute("BEGIN IMMEDIATE")
        try:
            conn.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
            conn.execute(
                "CREATE TABLE IF NOT EXISTS runs (run_id INTEGER PRIMARY KEY, seed INTEGER NOT NULL, "
                "status TEXT NOT NULL CHECK (status IN ('ok', 'failed')), error TEXT NOT NULL, "
                "dispersed TEXT NOT NULL, results TEXT NOT NULL)"
            )
            row = conn.execute("SELECT value FROM meta WHERE key = 'identity'").fetchone()
            if row is None:
                conn.executemany(
                    "INSERT INTO meta VALUES (?, ?)",
                    [("identity", ident), ("spec", campaign.spec_text), ("spec_dir", campaign.spec_dir),
                     ("runs", str(campaign.runs)), ("name", campaign.name)],
                )  # fmt: skip
            elif row[0] != ident:
                conn.execute("ROLLBACK")
                conn.close()
                raise ParameterError(
                    "--out", f"{os.fspath(directory or ':memory:')!r} holds another campaign: {_difference(json.loads(row[0]), json.loads(ident))}; "
                    "refusing to mix two campaigns in one store (use another --out)"
                )  # fmt: skip
            else:
                conn.execute("INSERT OR REPLACE INTO meta VALUES ('runs', ?)", (str(max(campaign.runs, store._stored_runs())),))
            conn.execute("COMMIT")
        except sqlite3.Error:
            conn.execute("ROLLBACK")
            raise
        return store

    def _stored_runs(self) -> int:
        row = self.conn.execute("SELECT value FROM meta WHERE key = 'runs'").fetchone()
        return int(row[0]) if row else 0

    @classmethod
    def read(cls, directory: str | os.PathLike[str]) -> Store:
        path = Path(directory) / STORE_NAME
        if not path.is_file():
            raise ParameterError("DIR", f"{os.fspath(directory)!r} holds no campaign ({STORE_NAME} is missing)")
        conn = cls._connect(str(path))
        return cls(conn, Path(directory))

    def close(self) -> None:
        self.conn.close()

    def meta(self, key: str) -> str | None:
        row = self.conn.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else str(row[0])

    def campaign(self) -> Campaign:
        """The campaign stored here, rebuilt from its stored specification with the
        base scenario and models it flew (the spec's files are not read again)."""
        spec = self.meta("spec") or ""
        runs = int(self.meta("runs") or "1")
        stored = json.loads(self.meta("identity") or "{}")
        where = _Where(spec, "the stored spec")
        c = Campaign._from_doc(tomllib.loads(spec), where, Path(self.meta("spec_dir") or "."), spec, runs, stored)
        if c.identity() != stored:
            raise ParameterError("DIR", f"{os.fspath(self.directory or '.')!r}: the stored campaign does not rebuild as it was "
                                 f"({_difference(stored, c.identity())}): a store of another uamgpr version?")  # fmt: skip
        return c

    def run_ids(self) -> set[int]:
        if self._ids is None:
            self._ids = {int(r[0]) for r in self.conn.execute("SELECT run_id FROM runs")}
        return self._ids

    def append(self, rec: RunRecord) -> None:
        """Store one run, in one transaction (a duplicate run id is refused)."""
        self.conn.execute(
            "INSERT INTO runs VALUES (?, ?, ?, ?, ?, ?)",
            (rec.run_id, rec.seed, rec.status, rec.error, json.dumps(rec.values), json.dumps(rec.results)),
        )
        self.run_ids().add(rec.run_id)

    def delete_failed(self) -> None:
        self.conn.execute("DELETE FROM runs WHERE status = 'failed'")
        self._ids = None

    def records(self) -> Iterator[RunRecord]:
        for run_id, seed, status, error, dispersed, results in self.conn.execute("SELECT * FROM runs ORDER BY run_id"):
            yield RunRecord(int(run_id), int(seed), status, error, json.loads(dispersed), json.loads(results))

    def record(self, run_id: int) -> RunRecord | None:
        row = self.conn.execute("SELECT * FROM runs WHERE run_id = ?", (run_id,)).fetchone()
        if row is None:
            return None
        return RunRecord(int(row[0]), int(row[1]), row[2], row[3], json.loads(row[4]), json.loads(row[5]))

    # models: kept beside the store (GaussianProcess.save), their hashes in it
    def save_models(self, models: Sequence[GaussianProcess]) -> None:
        self._models = tuple(models)
        if self.directory is None:
            return
        hashes = []
        for axis, gp in zip(AXES, models):
            path = gp.save(self.directory / MODELS_DIR / f"{axis}.json")
            hashes.append(_file_sha256(path))
        self.conn.execute("INSERT OR REPLACE INTO meta VALUES ('model_sha256', ?)", (json.dumps(hashes),))

    def load_models(self) -> tuple[GaussianProcess, ...] | None:
        if self._models is not None:
            return self._models
        stored = self.meta("model_sha256")
        if stored is None or self.directory is None:
            return None
        hashes = json.loads(stored)
        models = []
        for axis, sha in zip(AXES, hashes):
            path = self.directory / MODELS_DIR / f"{axis}.json"
            if not path.is_file() or _file_sha256(path) != sha:
                raise ParameterError(str(path), "is missing or changed since the campaign trained it")
            models.append(GaussianProcess.load(path))
        self._models = tuple(models)
        return self._models

    def table(self, campaign: Campaign) -> CampaignTable:
        return _table(campaign, self.records())


def _difference(stored: dict[str, Any], given: dict[str, Any]) -> str:
    for key in sorted(set(stored) | set(given)):
        if stored.get(key) != given.get(key):
            a, b = json.dumps(stored.get(key)), json.dumps(given.get(key))
            if len(a) + len(b) > 160:
                return f"'{key}' differs"
            return f"'{key}' is {a} there, {b} here"
    return "the specifications differ"


# ---------------------------------------------------------------------- tables


@dataclass(frozen=True)
class CampaignTable:
    """Rows of equal length under ``columns`` (plain Python values; None where a metric
    does not apply or a run failed). ``to_csv()``, ``to_pandas()``, ``column(name)``."""

    columns: tuple[str, ...]
    rows: list[tuple[Any, ...]]

    def column(self, name: str) -> list[Any]:
        i = self.columns.index(name)
        return [r[i] for r in self.rows]

    def to_csv(self, f: IO[str] | None = None) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow(["" if v is None else repr(v) if isinstance(v, float) else v for v in r])
        text = buf.getvalue()
        if f is not None:
            f.write(text)
        return text

    def to_pandas(self) -> Any:
        pd = importlib.import_module("pandas")
        return pd.DataFrame.from_records(self.rows, columns=list(self.columns))

    def __len__(self) -> int:
        return len(self.rows)


def metric_columns() -> list[str]:
    return [f"{axis}.{m}" for axis in AXES for m in METRICS]


def _table(campaign: Campaign, records: Iterable[RunRecord]) -> CampaignTable:
    paths = [d.path for d in campaign.dispersions]
    mcols = metric_columns()
    rows = []
    for rec in records:
        for name in campaign.controllers:
            res = rec.results.get(name, {"error": "not flown"})
            metrics = res.get("metrics")
            cells = [
                (metrics[col.split(".")[0]].get(col.split(".")[1]) if metrics else None) for col in mcols
            ]
            rows.append((rec.run_id, rec.seed, name, "ok" if metrics else "failed", res.get("error", ""),
                         *(rec.values.get(p) for p in paths), *cells))  # fmt: skip
    return CampaignTable(("run_id", "seed", "controller", "status", "error", *paths, *mcols), rows)


def load_table(directory: str | os.PathLike[str]) -> CampaignTable:
    """The table of the campaign stored in ``directory``: one row per run and controller."""
    store = Store.read(directory)
    try:
        return store.table(store.campaign())
    finally:
        store.close()


def write_table(table: CampaignTable, path: str | os.PathLike[str], fmt: str) -> Path:
    """Write ``table`` as CSV or Parquet (pandas and pyarrow), atomically."""
    if fmt == "csv":
        data = table.to_csv().encode()
    else:
        buf = io.BytesIO()
        table.to_pandas().to_parquet(buf, index=False)
        data = buf.getvalue()

    def write(f: IO[bytes]) -> None:
        f.write(data)

    return atomic_write(path, write)
