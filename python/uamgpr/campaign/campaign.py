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
it; adding a dispersion leaves the others' draws as they were. The master ``seed`` and
``[models] seed`` are 0 … 2³¹ − 1 (:data:`uamgpr.validation.SEED_MAX`, the one bound of a
study's seeds); run seeds are 0 … 2⁶³ − 1.

Every run flies the scenario with its drawn values; what is recorded is read back from
the :class:`~uamgpr.sim.scenario.Scenario` object flown (a value that does not read back
equal fails the run, so no dispersion is silently dropped). Metrics per controller and
axis are those of :func:`uamgpr.sim.metrics.flight_metrics`, reduced in the core while
flying (``_core.simulate(reduce=...)``: compensated sums, maxima and counts per
sample), so that no history is kept and memory does not grow with the campaign. The
``nominal`` flight (the scenario without disturbance or model error, as in
:mod:`uamgpr.study.reproduce`) is the reference of ``rmse_vs_disturbance_free_deg``; its attitude is
flown once per distinct nominal scenario and worker and kept in a small cache. The
GPR flies with the posterior mean only (its variance is no metric). ``hybrid`` and
``hybrid_indi`` fly structure-aware models trained once per campaign on the base
scenario's disturbance (``[models] seed``), kept beside the store as the GPR's are.

Store: one SQLite file (``DIR/campaign.sqlite``, standard library), one transaction per
finished run, write-ahead log. A run is either stored whole or not at all, so a
campaign killed at any moment (``kill -9``) resumes with the same ``--out``: the runs
stored are kept, the others flown, none twice (the run id is the primary key). The
specification that identifies the campaign (everything but the number of runs, with
the base scenario and model files resolved) is stored in it; another specification is
refused. Why SQLite rather than Parquet parts: appends of one small record with
atomic commit and crash recovery are what it does, with no extra dependency; the table
is exported to CSV or Parquet on demand (:func:`load_table`).

This module holds the two classes that refer to each other, :class:`Campaign` (it runs
into a :class:`Store`) and :class:`Store` (it rebuilds the :class:`Campaign` it holds);
the specification's parts are in :mod:`~uamgpr.campaign.spec`, the workers in
:mod:`~uamgpr.campaign.run`, the pools in :mod:`~uamgpr.campaign.executors`, the table in
:mod:`~uamgpr.campaign.table`.
"""

from __future__ import annotations

import contextlib
import copy
import json
import os
import sqlite3
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..learn.controllers import CAMPAIGN_CONTROLLERS, MODEL_CONTROLLERS, STRUCTURE_CONTROLLERS, controller_flight
from ..learn.data import paper_dataset
from ..learn.gp import GaussianProcess
from ..learn.training import train_models, train_structure_models
from ..sim.flight import SimulationResult, simulate
from ..sim.metrics import AXES
from ..sim.scenario import Scenario, scenario_from_dict
from ..validation import SEED_MAX
from .._io import parse_toml, toml_source
from .executors import fly_all, local_pool
from .run import RunRecord, applied, fly_metrics, nominal_attitude
from .spec import (
    SPEC_KEYS,
    Dispersion,
    ModelSource,
    Where,
    base_scenario,
    dispersion,
    file_sha256,
    model_source,
    parse_path,
    set_path,
    support,
    whole_number,
)
from .table import METRICS, CampaignTable, build_table

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["MODELS_DIR", "STORE_NAME", "Campaign", "Job", "Store", "load_table"]

STORE_NAME = "campaign.sqlite"
MODELS_DIR = "models"
#: The kind (file prefix) of the structure-aware models of ``hybrid`` and ``hybrid_indi``.
STRUCTURE = "structure_"
_FORMAT = 1
_MAX_RUNS = 10_000_000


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
        text, origin, path = toml_source(source, "campaign", 4 * 2**20)
        spec_dir = Path.cwd() if path is None else path.resolve().parent
        doc = parse_toml(text, origin)
        return cls._from_doc(doc, Where(text, origin), spec_dir, text, runs)

    @classmethod
    def _from_doc(cls, doc: dict[str, Any], where: Where, spec_dir: Path, text: str, runs: int | None,
                  stored: dict[str, Any] | None = None) -> Campaign:  # fmt: skip
        """``stored``: a store's identity, whose base scenario and models stand for the
        spec's files (which may have moved or changed since)."""
        for key in doc:
            if key not in SPEC_KEYS:
                raise ParameterError(where([key]), f"is not a known key; known keys: {', '.join(SPEC_KEYS)}")
        for key in ("runs", "seed", "scenario", "controllers"):
            if key not in doc:
                raise ParameterError(f"{key} ({where.origin})", "is missing: a campaign needs runs, seed, scenario and controllers")
        name = doc.get("name", "campaign")
        description = doc.get("description", "")
        for key, value in (("name", name), ("description", description)):
            if not isinstance(value, str):
                raise ParameterError(where([key]), f"must be a string, got {type(value).__name__}")
        n = whole_number(where, ["runs"], doc["runs"], 1, _MAX_RUNS)
        if runs is not None:
            if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= _MAX_RUNS:
                raise ParameterError("runs", f"must be a whole number within 1..{_MAX_RUNS}, got {runs!r}")
            n = runs
        seed = whole_number(where, ["seed"], doc["seed"], 0, SEED_MAX)
        if stored is not None:
            base = scenario_from_dict(tomllib.loads(stored["base_scenario"]), "", "the stored base scenario")
        else:
            base = base_scenario(where, doc["scenario"], spec_dir)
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
                models = model_source(where, doc.get("models", {}), spec_dir)
        raw_disp = doc.get("dispersions", [])
        if not isinstance(raw_disp, list):
            raise ParameterError(where(["dispersions"]), "must be an array of tables [[dispersions]]")
        base_doc = base.to_dict()
        dispersions = tuple(dispersion(where, k, d, base_doc) for k, d in enumerate(raw_disp))
        seen: set[str] = set()
        for k, d in enumerate(dispersions):
            key = ".".join(map(str, d.tokens))
            if key in seen:
                raise ParameterError(where(["dispersions", k, "path"]), f"{d.path!r} is dispersed twice")
            seen.add(key)
        _check_support(where, base_doc, dispersions)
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
        return _dispersed(self.base.to_dict(), values)

    def plan(self, run_ids: Iterable[int] | None = None) -> CampaignTable:
        """The dry run: one row per run with its seed, its intended values, and whether
        the scenario they make is valid (``status`` ok or invalid, with the error)."""
        return CampaignTable(self.plan_columns(), list(self.plan_rows(run_ids)))

    def plan_columns(self) -> tuple[str, ...]:
        """The columns of :meth:`plan`."""
        return ("run_id", "seed", "status", "error", *(d.path for d in self.dispersions))

    def plan_rows(self, run_ids: Iterable[int] | None = None) -> Iterator[tuple[Any, ...]]:
        """:meth:`plan`'s rows one at a time, drawn as they are asked for (a plan of
        millions of runs needs no memory for them)."""
        ids = range(self.runs) if run_ids is None else run_ids
        paths = [d.path for d in self.dispersions]
        for k in ids:
            values = self.draw(k)
            try:
                self.scenario(values)
                status, error = "ok", ""
            except ParameterError as e:
                status, error = "invalid", str(e)
            yield (k, self.run_seed(k), status, error, *(values[p] for p in paths))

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
            structure = self._structure_models(store, say)
            job = Job(self.base.to_dict(), self.dispersions, self.controllers, models, self.seed, structure)
            if retry_failed:
                store.delete_failed()
            todo = [k for k in range(self.runs) if k not in store.run_ids()]
            if todo:
                own = executor is None
                ex = executor if executor is not None else local_pool(pool, workers)
                try:
                    fly_all(store, ex, job, todo, workers, batch, progress, self.name)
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
            seed = self.models.seed or 0
            say(f"training 3 GPs on {self.base.name}'s disturbance (seed {seed}, N = 50)")
            dataset = paper_dataset(self.base.disturbance, seed=seed, control_rate_hz=self.base.rate_hz)
            loaded = train_models(dataset, seed=seed)
        store.save_models(loaded)
        return loaded

    def _structure_models(self, store: Store, say: Callable[[str], None]) -> tuple[GaussianProcess, ...] | None:
        if self.models is None or not any(c in STRUCTURE_CONTROLLERS for c in self.controllers):
            return None
        stored = store.load_models(STRUCTURE)
        if stored is not None:
            return stored
        seed = self.models.seed or 0
        say(f"training 3 structure-aware GPs on an identification flight in {self.base.name}'s conditions (seed {seed})")
        trained = train_structure_models(self.base, seed=seed)
        store.save_models(trained, STRUCTURE)
        return trained

    # ------------------------------------------------------------------ replay

    def replay(
        self, record: RunRecord, controller: str, models: Sequence[GaussianProcess] | None,
        structure_models: Sequence[GaussianProcess] | None = None,
    ) -> tuple[SimulationResult, dict[str, dict[str, float]]]:  # fmt: skip
        """Fly run ``record`` again with ``controller`` (``structure_models``: those of
        ``hybrid`` and ``hybrid_indi``): its full history and metrics (equal to the
        recorded ones bit for bit when nothing changed)."""
        if controller not in self.controllers:
            raise ParameterError("--controller", f"must be one of this campaign's {', '.join(self.controllers)}, got {controller!r}")
        scenario = self.scenario(record.values)
        applied(scenario, record.values)
        nominal = None if controller == "nominal" else nominal_attitude(scenario)
        fly, estimator = controller_flight(
            controller, scenario, models, with_variance=False, structure_models=structure_models
        )
        metrics = fly_metrics(fly, estimator, nominal)
        return simulate(fly, estimator), metrics



@dataclass(frozen=True)
class Job:
    """What a worker needs to fly runs (pickled with each batch)."""

    base_doc: dict[str, Any]
    dispersions: tuple[Dispersion, ...]
    controllers: tuple[str, ...]
    models: tuple[GaussianProcess, ...] | None
    seed: int
    structure_models: tuple[GaussianProcess, ...] | None = None

    def campaign(self) -> Campaign:
        base = scenario_from_dict(copy.deepcopy(self.base_doc), "", "base")
        return Campaign("worker", 1, self.seed, base, self.controllers, self.dispersions)



# ---------------------------------------------------------------------- store


class Store:
    """The campaign's SQLite store (module docs). ``Store.open(DIR, campaign)`` creates
    or reopens it, refusing another campaign's directory; ``Store.read(DIR)`` opens an
    existing one to read."""

    def __init__(self, conn: sqlite3.Connection, directory: Path | None) -> None:
        self.conn = conn
        self.directory = directory
        self._ids: set[int] | None = None
        self._models: dict[str, tuple[GaussianProcess, ...]] = {}

    @staticmethod
    def _connect(path: str) -> sqlite3.Connection:
        try:
            conn = sqlite3.connect(path, isolation_level=None, check_same_thread=False, timeout=30.0)
            if path != ":memory:":
                conn.execute("PRAGMA journal_mode=WAL")
            # WAL with synchronous=NORMAL: a committed run survives the process being killed
            # (the log is written before commit returns); only a power cut may lose the last
            # commits, never corrupt the file.
            conn.execute("PRAGMA synchronous=NORMAL")
            if path != ":memory:":
                tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
                if tables and not {"meta", "runs"} <= tables:
                    conn.close()
                    raise ParameterError(path, f"is an SQLite file of something else (tables {', '.join(sorted(tables))}), not a campaign store")
        except (sqlite3.DatabaseError, UnicodeDecodeError) as e:  # a corrupt schema's message may not even decode
            raise ParameterError(path, f"is not a readable campaign store: {e} (corrupt, or not an SQLite file)") from None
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
        with self._reading():
            row = self.conn.execute("SELECT value FROM meta WHERE key = 'runs'").fetchone()
            return int(row[0]) if row else 0

    @contextlib.contextmanager
    def _reading(self) -> Iterator[None]:
        """What the store holds, read: anything but a well-formed campaign store (a
        corrupt page, text that is not UTF-8, JSON or TOML that does not parse, a missing
        table or value) is one ParameterError naming the file; a ParameterError about
        what the store holds (a stored spec that no longer reads) passes as it is."""
        try:
            yield
        except ParameterError:
            raise
        except (sqlite3.Error, ValueError, TypeError, KeyError, IndexError) as e:
            where = os.fspath(self.directory / STORE_NAME) if self.directory is not None else ":memory:"
            what = f"{type(e).__name__}: {e}".replace("\n", " ")
            raise ParameterError(where, f"is not a readable campaign store: {what} (corrupt, or not written by uamgpr)") from None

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
        with self._reading():
            row = self.conn.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
            return None if row is None else str(row[0])

    def campaign(self) -> Campaign:
        """The campaign stored here, rebuilt from its stored specification with the
        base scenario and models it flew (the spec's files are not read again)."""
        with self._reading():
            return self._campaign()

    def _campaign(self) -> Campaign:
        spec = self.meta("spec") or ""
        runs = int(self.meta("runs") or "1")
        stored = json.loads(self.meta("identity") or "{}")
        if stored.get("format", _FORMAT) != _FORMAT:
            raise ParameterError(str(self.directory or "."), f"holds a campaign store of format {stored.get('format')!r}; this uamgpr reads format {_FORMAT}")
        where = Where(spec, "the stored spec")
        c = Campaign._from_doc(tomllib.loads(spec), where, Path(self.meta("spec_dir") or "."), spec, runs, stored)
        if c.identity() != stored:
            raise ParameterError("DIR", f"{os.fspath(self.directory or '.')!r}: the stored campaign does not rebuild as it was "
                                 f"({_difference(stored, c.identity())}): a store of another uamgpr version?")  # fmt: skip
        return c

    def run_ids(self) -> set[int]:
        if self._ids is None:
            with self._reading():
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
        with self._reading():
            for row in self.conn.execute("SELECT * FROM runs ORDER BY run_id"):
                yield _record(row)

    def record(self, run_id: int) -> RunRecord | None:
        """Run ``run_id``'s record, None when it is not stored; an id no campaign can have
        (outside 0 … the largest number of runs − 1) is refused, naming ``RUN_ID``."""
        if not 0 <= run_id < _MAX_RUNS:
            raise ParameterError("RUN_ID", f"must be within 0..{_MAX_RUNS - 1} (a campaign has at most {_MAX_RUNS} runs), got {run_id}")
        with self._reading():
            row = self.conn.execute("SELECT * FROM runs WHERE run_id = ?", (run_id,)).fetchone()
            return None if row is None else _record(row)

    # models: kept beside the store (GaussianProcess.save), their hashes in it; ``kind``
    # "" for the GPR's (models/roll.json, ...), STRUCTURE for the hybrid's
    # (models/structure_roll.json, ...)
    def save_models(self, models: Sequence[GaussianProcess], kind: str = "") -> None:
        self._models[kind] = tuple(models)
        if self.directory is None:
            return
        hashes = []
        for axis, gp in zip(AXES, models):
            path = gp.save(self.directory / MODELS_DIR / f"{kind}{axis}.json")
            hashes.append(file_sha256(path))
        self.conn.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (f"{kind}model_sha256", json.dumps(hashes)))

    def load_models(self, kind: str = "") -> tuple[GaussianProcess, ...] | None:
        """The models of ``kind`` stored beside the campaign (see :meth:`save_models`),
        None when it trained none."""
        if kind in self._models:
            return self._models[kind]
        stored = self.meta(f"{kind}model_sha256")
        if stored is None or self.directory is None:
            return None
        with self._reading():
            hashes = [str(h) for h in json.loads(stored)]
        models = []
        for axis, sha in zip(AXES, hashes):
            path = self.directory / MODELS_DIR / f"{kind}{axis}.json"
            if not path.is_file() or file_sha256(path) != sha:
                raise ParameterError(str(path), "is missing or changed since the campaign trained it")
            models.append(GaussianProcess.load(path))
        self._models[kind] = tuple(models)
        return self._models[kind]

    def table(self, campaign: Campaign) -> CampaignTable:
        with self._reading():  # a stored run whose results miss a metric is corrupt too
            return build_table(campaign, self.records())


def _dispersed(base_doc: dict[str, Any], values: dict[str, Any]) -> Scenario:
    """The scenario of the document ``base_doc`` (left as it is) with ``values`` (path →
    value) applied, validated as a scenario file is (a ParameterError names the key)."""
    doc = copy.deepcopy(base_doc)
    for path, value in values.items():
        set_path(doc, parse_path(path), value)
    return scenario_from_dict(doc, "", "dispersed")


def _check_support(where: Where, base_doc: dict[str, Any], dispersions: tuple[Dispersion, ...]) -> None:
    """Refuse a dispersion that can draw a value the scenario refuses, before a store is
    made: each bound of its support (:func:`~uamgpr.campaign.spec.support`) is set alone
    in the base scenario, which must then be valid. The valid values of every scenario
    key form an interval (a sign, a range, a list of names), so its bounds decide; a
    combination of dispersions that is invalid only together is found per run by the dry
    run (``plan``) and fails that run, naming it."""
    for k, d in enumerate(dispersions):
        for parameter, value in support(d):
            try:
                _dispersed(base_doc, {d.path: value})
            except ParameterError as e:
                raise ParameterError(
                    where(["dispersions", k, parameter.partition("[")[0]]),
                    f"= {value!r} sets {d.path} to a value the scenario refuses: {e}",
                ) from None


def _record(row: tuple[Any, ...]) -> RunRecord:
    """A stored row as a run record (its types checked: a corrupt row is an error)."""
    run_id, seed, status, error, dispersed, results = row
    if status not in ("ok", "failed") or not isinstance(error, str):
        raise ValueError(f"run {run_id!r} has the status {status!r}")
    values, outcome = json.loads(dispersed), json.loads(results)
    if not isinstance(values, dict) or not isinstance(outcome, dict):
        raise ValueError(f"run {run_id!r} holds {type(values).__name__} and {type(outcome).__name__}, not tables")
    return RunRecord(int(run_id), int(seed), status, error, values, outcome)


def _difference(stored: dict[str, Any], given: dict[str, Any]) -> str:
    for key in sorted(set(stored) | set(given)):
        if stored.get(key) != given.get(key):
            a, b = json.dumps(stored.get(key)), json.dumps(given.get(key))
            if len(a) + len(b) > 160:
                return f"'{key}' differs"
            return f"'{key}' is {a} there, {b} here"
    return "the specifications differ"



def load_table(directory: str | os.PathLike[str]) -> CampaignTable:
    """The table of the campaign stored in ``directory``: one row per run and controller."""
    store = Store.read(directory)
    try:
        return store.table(store.campaign())
    finally:
        store.close()

