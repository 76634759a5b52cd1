"""Monte Carlo campaigns (issue 10): determinism across workers, pools and Dask; the
dispersions against scipy's distributions; applied = intended; replay; the store; bad
input naming its key and line."""

from __future__ import annotations

import json
import math
import sqlite3
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import uamgpr
from uamgpr import campaign as C
from uamgpr.campaign import run as campaign_run
from uamgpr.campaign import Campaign, Store, fly_metrics, load_table
from uamgpr.cli import main
from reference_metrics import flight_metrics

# Every kind of dispersion, on a scenario with sensors (their seed dispersed too), with
# baseline, observer and GPR (models from files, so that no test trains twice).
SPEC = """\
name = "determinism"
runs = 24
seed = 7
scenario = "sensor_noise"
controllers = ["baseline", "observer", "gpr"]

[models]
files = ["{models}/roll.json", "{models}/pitch.json", "{models}/yaw.json"]

[[dispersions]]
path = "disturbance.inertia_error"
dist = "uniform"
low = -0.3
high = 0.3

[[dispersions]]
path = "disturbance.rate[1]"
dist = "normal"
mean = 0.87
std = 0.1

[[dispersions]]
path = "steps[0].pitch"
dist = "truncnormal"
mean = 0.17
std = 0.05
low = 0.1
high = 0.25

[[dispersions]]
path = "sensors.seed"
dist = "seed"

[[dispersions]]
path = "sensors.gyro_noise_density"
dist = "choice"
values = [0.004, 0.008, 0.016]
weights = [1, 2, 1]
"""


@pytest.fixture(scope="module")
def models_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("models")
    from uamgpr.data import paper_dataset
    from uamgpr.reproduce import train_models

    base = uamgpr.scenarios.get("sensor_noise")
    for axis, gp in zip(("roll", "pitch", "yaw"), train_models(paper_dataset(base.disturbance, seed=3), seed=3)):
        gp.save(d / f"{axis}.json")
    return d


@pytest.fixture(scope="module")
def spec_file(models_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("spec") / "spec.toml"
    p.write_text(SPEC.format(models=models_dir))
    return p


@pytest.fixture(scope="module")
def reference(spec_file: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, C.CampaignTable]:
    """The campaign flown once, on one thread, into a store."""
    out = tmp_path_factory.mktemp("ref") / "campaign"
    table = Campaign.from_toml(spec_file).run(out, workers=1)
    return out, table


# ---------------------------------------------------------------------- determinism


def test_table_shape_and_no_failures(reference: tuple[Path, C.CampaignTable]) -> None:
    out, table = reference
    assert len(table) == 24 * 3
    assert table.column("status") == ["ok"] * len(table)
    assert sorted(set(table.column("run_id"))) == list(range(24))
    assert load_table(out) == table


@pytest.mark.parametrize("workers,pool", [(2, "threads"), (2, "processes"), (1, "processes")])
def test_same_table_any_workers_and_pool(spec_file: Path, reference: Any, workers: int, pool: str) -> None:
    table = Campaign.from_toml(spec_file).run(None, workers=workers, pool=pool, batch=5)
    assert table == reference[1]


def test_same_table_with_any_executor(spec_file: Path, reference: Any) -> None:
    with ThreadPoolExecutor(3) as ex:
        assert Campaign.from_toml(spec_file).run(None, executor=ex, batch=1) == reference[1]
    with ProcessPoolExecutor(2) as pex:
        assert Campaign.from_toml(spec_file).run(None, executor=pex, batch=7) == reference[1]


@pytest.mark.parametrize("processes", [False, True])
def test_same_table_on_a_dask_local_cluster(spec_file: Path, reference: Any, processes: bool) -> None:
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=processes, dashboard_address=None, scheduler_port=0
    ) as cluster, distributed.Client(cluster) as client:
        table = Campaign.from_toml(spec_file).run(None, executor=client.get_executor(), workers=2)
        if not processes:
            # The command line's --scheduler, on the same cluster, into a store.
            out = spec_file.parent / "dask-cli"
            assert main(["campaign", "run", str(spec_file), "--out", str(out), "--scheduler", cluster.scheduler_address]) == 0
            assert load_table(out) == reference[1]
    assert table == reference[1]


def test_run_k_does_not_depend_on_the_number_of_runs(spec_file: Path, reference: Any) -> None:
    """A campaign of 7 runs holds the first 7 runs of the campaign of 24."""
    small = Campaign.from_toml(spec_file, runs=7).run(None)
    assert small.rows == [r for r in reference[1].rows if r[0] < 7]


# ---------------------------------------------------------------------- what is recorded


def test_applied_equals_intended_in_every_record(spec_file: Path, reference: Any) -> None:
    out, _ = reference
    campaign = Campaign.from_toml(spec_file)
    store = Store.read(out)
    records = list(store.records())
    store.close()
    for rec in records:
        assert rec.seed == campaign.run_seed(rec.run_id)
        assert rec.values == campaign.draw(rec.run_id)
        flown = campaign.scenario(rec.values)
        # Independently of the campaign's own read-back: the attributes by name.
        assert flown.disturbance.inertia_error == rec.values["disturbance.inertia_error"]
        assert flown.plant.inertia == tuple(i * (1 + rec.values["disturbance.inertia_error"]) for i in flown.vehicle.inertia)
        assert flown.disturbance.rate[1] == rec.values["disturbance.rate[1]"]
        assert flown.steps[0].pitch == rec.values["steps[0].pitch"]
        assert flown.sensors is not None and flown.sensors.seed == rec.values["sensors.seed"]
        assert flown.sensors.gyro_noise_density == rec.values["sensors.gyro_noise_density"]


def test_a_value_not_applied_fails_the_run(spec_file: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Basilisk's failure: a dispersion silently dropped. Here the run fails, saying so."""
    campaign = Campaign.from_toml(spec_file, runs=3)
    real = Campaign.scenario

    def drop_pitch(self: Campaign, values: dict[str, Any]) -> uamgpr.Scenario:
        return real(self, {k: v for k, v in values.items() if k != "steps[0].pitch"})

    monkeypatch.setattr(Campaign, "scenario", drop_pitch)
    table = campaign.run(None)
    assert set(table.column("status")) == {"failed"}
    assert all("steps[0].pitch" in e and "was not applied" in e for e in table.column("error"))


def test_metrics_reduced_in_the_core_are_flight_metrics() -> None:
    """The core's reduction while flying against the numpy reference (reference_metrics) on the
    full histories (numpy, boolean masks), to rounding."""
    worst = 0.0
    for name in ("case2_plus30", "rotor_failure", "rotor_failure_midflight", "turbulence", "payload_drop", "gust"):
        sc = uamgpr.scenarios.get(name)
        nominal = uamgpr.simulate(sc.disturbance_free())
        assert nominal.t[0] == 0.0
        for est in (None, uamgpr.Estimator.observer(sc.vehicle)):
            r = uamgpr.simulate(sc, est)
            for nom in (nominal, None):
                want = flight_metrics(r, nom, est is not None)
                got = fly_metrics(sc, est, None if nom is None else np.ascontiguousarray(nom.euler))
                assert set(got) == set(want)
                for axis in got:
                    assert set(got[axis]) == {k for k, v in want[axis].items() if isinstance(v, float)}
                    for k, v in got[axis].items():
                        w = want[axis][k]
                        assert isinstance(w, float)
                        assert v == pytest.approx(w, rel=1e-12, abs=1e-12), (name, axis, k)
                        worst = max(worst, abs(v - w) / max(abs(w), 1e-300))
    assert worst < 1e-12


def test_failed_runs_are_recorded_and_the_campaign_goes_on(tmp_path: Path) -> None:
    spec = """
runs = 60
seed = 1
scenario = "case1"
controllers = ["baseline"]
[[dispersions]]
path = "disturbance.inertia_error"
dist = "normal"
mean = -0.5
std = 0.4
"""
    table = Campaign.from_toml(spec).run(tmp_path / "c")
    values = table.column("disturbance.inertia_error")
    statuses = table.column("status")
    assert len(table) == 60
    for v, s, e in zip(values, statuses, table.column("error")):
        if v <= -1.0:  # the plant's inertia would be zero or negative
            assert s == "failed" and "disturbance.inertia_error" in e
        else:
            assert s == "ok" and e == ""
    assert "failed" in statuses and "ok" in statuses


# ---------------------------------------------------------------------- dispersions


def test_dispersions_match_scipy_distributions() -> None:
    """Kolmogorov–Smirnov of each dispersed value over a large dry run against scipy's
    distribution (and a chi-square test of the choice's frequencies)."""
    stats = pytest.importorskip("scipy.stats")
    spec = SPEC.replace('[models]\nfiles = ["{models}/roll.json", "{models}/pitch.json", "{models}/yaw.json"]\n', "")
    spec = spec.replace('"observer", "gpr"]', '"observer"]').replace("runs = 24", "runs = 4000")
    campaign = Campaign.from_toml(spec)
    plan = campaign.plan()
    assert set(plan.column("status")) == {"ok"}
    p = {}
    p["uniform"] = stats.kstest(plan.column("disturbance.inertia_error"), stats.uniform(-0.3, 0.6).cdf).pvalue
    p["normal"] = stats.kstest(plan.column("disturbance.rate[1]"), stats.norm(0.87, 0.1).cdf).pvalue
    a, b = (0.1 - 0.17) / 0.05, (0.25 - 0.17) / 0.05
    p["truncnormal"] = stats.kstest(plan.column("steps[0].pitch"), stats.truncnorm(a, b, loc=0.17, scale=0.05).cdf).pvalue
    seeds = np.array(plan.column("sensors.seed"), dtype=np.float64)
    p["seed"] = stats.kstest(seeds, stats.uniform(0, 2.0**63).cdf).pvalue
    choice = plan.column("sensors.gyro_noise_density")
    counts = [choice.count(v) for v in (0.004, 0.008, 0.016)]
    p["choice"] = stats.chisquare(counts, [1000, 2000, 1000]).pvalue
    for name, pv in p.items():
        assert pv > 1e-3, (name, pv)
    # A truncated normal far in one tail keeps its shape (the mirrored inverse CDF).
    tail = C.Dispersion("x", "truncnormal", low=3.0, high=3.5, mean=0.0, std=1.0)
    rng = np.random.default_rng(0)
    draws = [tail.draw(rng) for _ in range(3000)]
    assert min(draws) >= 3.0 and max(draws) <= 3.5
    assert stats.kstest(draws, stats.truncnorm(3.0, 3.5).cdf).pvalue > 1e-3


def test_adding_a_dispersion_leaves_the_others_draws() -> None:
    one = Campaign.from_toml(SPEC.split("[[dispersions]]\npath = \"disturbance.rate[1]\"")[0].replace(
        '[models]\nfiles = ["{models}/roll.json", "{models}/pitch.json", "{models}/yaw.json"]\n', "").replace(', "gpr"', ""))
    spec_all = SPEC.replace('[models]\nfiles = ["{models}/roll.json", "{models}/pitch.json", "{models}/yaw.json"]\n', "")
    full = Campaign.from_toml(spec_all.replace(', "gpr"', ""))
    for k in range(20):
        assert one.draw(k)["disturbance.inertia_error"] == full.draw(k)["disturbance.inertia_error"]


def test_per_axis_inertia_error() -> None:
    sc = uamgpr.scenarios.get("case1").with_(disturbance=uamgpr.Disturbance((0.0, 0.0, 0.0), (0.1, -0.2, 0.3)))
    i = sc.vehicle.inertia
    assert sc.plant.inertia == (i[0] * 1.1, i[1] * 0.8, i[2] * 1.3)
    assert uamgpr.Scenario.from_toml(sc.to_toml()) == sc
    with pytest.raises(uamgpr.ParameterError) as e:
        uamgpr.Disturbance((0.0, 0.0, 0.0), (0.1, -1.0, 0.3))
    assert e.value.field == "disturbance.inertia_error[1]"


# ---------------------------------------------------------------------- replay, store


@pytest.mark.parametrize("controller", ["baseline", "observer", "gpr"])
def test_replay_reproduces_the_recorded_metrics(reference: Any, tmp_path: Path, controller: str,
                                                capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    out, table = reference
    assert main(["campaign", "replay", str(out), "5", "--out", str(tmp_path / "r.npz"), "--controller", controller]) == 0
    assert "metrics identical to the campaign's record" in capsys.readouterr().out
    store = Store.read(out)
    rec = store.record(5)
    campaign, models = store.campaign(), store.load_models()
    store.close()
    assert rec is not None
    result, metrics = campaign.replay(rec, controller, models)
    assert metrics == rec.results[controller]["metrics"]
    # Recomputed independently from the replayed history with the numpy reference.
    saved = np.load(tmp_path / "r.npz")
    np.testing.assert_array_equal(saved["euler"], result.euler)
    nominal = uamgpr.simulate(result.scenario.disturbance_free())
    want = flight_metrics(result, nominal, controller != "baseline")
    for axis, m in metrics.items():
        for k, v in m.items():
            assert v == pytest.approx(want[axis][k], rel=1e-12, abs=1e-12)


def test_store_is_one_transaction_per_run_and_refuses_duplicates(tmp_path: Path) -> None:
    spec = 'runs = 3\nseed = 1\nscenario = "case1"\ncontrollers = ["baseline"]\n'
    Campaign.from_toml(spec).run(tmp_path / "c")
    conn = sqlite3.connect(tmp_path / "c" / C.STORE_NAME)
    assert conn.execute("SELECT COUNT(*), COUNT(DISTINCT run_id) FROM runs").fetchone() == (3, 3)
    with pytest.raises(sqlite3.IntegrityError):
        conn.execute("INSERT INTO runs SELECT * FROM runs WHERE run_id = 0")
    conn.close()
    # Running again flies nothing and changes nothing.
    before = load_table(tmp_path / "c")
    assert Campaign.from_toml(spec).run(tmp_path / "c") == before
    # More runs extend the same campaign.
    assert len(Campaign.from_toml(spec, runs=5).run(tmp_path / "c")) == 5


def test_retry_failed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    spec = 'runs = 4\nseed = 1\nscenario = "case1"\ncontrollers = ["baseline"]\n'
    real = campaign_run._fly_controller

    def flaky(*args: Any) -> Any:
        raise RuntimeError("transient")

    monkeypatch.setattr(campaign_run, "_fly_controller", flaky)
    t = Campaign.from_toml(spec).run(tmp_path / "c")
    assert set(t.column("status")) == {"failed"} and "RuntimeError: transient" in t.column("error")[0]
    monkeypatch.setattr(campaign_run, "_fly_controller", real)
    assert set(Campaign.from_toml(spec).run(tmp_path / "c").column("status")) == {"failed"}
    assert set(Campaign.from_toml(spec).run(tmp_path / "c", retry_failed=True).column("status")) == {"ok"}


# ---------------------------------------------------------------------- CLI


def test_cli_example_runs_as_it_is(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign", "example"]) == 0
    spec = tmp_path / "example.toml"
    spec.write_text(capsys.readouterr().out)
    Campaign.from_toml(spec)
    assert main(["campaign", "run", str(spec), "--out", str(tmp_path / "c"), "--runs", "6", "--workers", "2"]) == 0
    assert "6 runs stored" in capsys.readouterr().out
    table = load_table(tmp_path / "c")
    assert len(table) == 18 and set(table.column("status")) == {"ok"}
    assert (tmp_path / "c" / "models" / "roll.json").is_file()

    # table: CSV to stdout and to a file, Parquet; pandas loads each in one call.
    pd = pytest.importorskip("pandas")
    assert main(["campaign", "table", str(tmp_path / "c")]) == 0
    import io

    df = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert len(df) == 18 and list(df.columns) == list(table.columns)
    assert df["roll.peak_error_deg"].tolist() == table.column("roll.peak_error_deg")
    assert main(["campaign", "table", str(tmp_path / "c"), "--out", str(tmp_path / "t.csv")]) == 0
    assert len(pd.read_csv(tmp_path / "t.csv")) == 18
    pytest.importorskip("pyarrow")
    assert main(["campaign", "table", str(tmp_path / "c"), "--format", "parquet", "--out", str(tmp_path / "t.parquet")]) == 0
    assert pd.read_parquet(tmp_path / "t.parquet")["run_id"].tolist() == table.column("run_id")


def test_cli_dry_run_flies_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(campaign_run, "_simulate_raw", None)  # anything flown would raise
    spec = tmp_path / "s.toml"
    spec.write_text(C.EXAMPLE_SPEC)
    assert main(["campaign", "run", str(spec), "--out", str(tmp_path / "c"), "--dry-run", "--runs", "5"]) == 0
    out = capsys.readouterr().out
    assert out == (tmp_path / "c" / "plan.csv").read_text()
    assert out.splitlines()[0] == "run_id,seed,status,error,disturbance.inertia_error,disturbance.rate[0],steps[0].roll,allocation"
    assert len(out.splitlines()) == 6
    assert not (tmp_path / "c" / C.STORE_NAME).exists()


def test_cli_report(reference: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, table = reference
    assert main(["campaign", "report", str(out), "--out", str(tmp_path / "rep")]) == 0
    md = (tmp_path / "rep" / "report.md").read_text()
    assert md == capsys.readouterr().out
    for part in ("## Statistics", "## Paired comparison", "## Ten worst runs by roll.peak_error_deg", "ecdf_peak_error_deg.png",
                 "scatter.png"):  # fmt: skip
        assert part in md
    assert (tmp_path / "rep" / "scatter.png").stat().st_size > 1000
    # The statistics against numpy on the table.
    from uamgpr.campaign_report import paired, statistics

    campaign = Campaign.from_toml(Store.read(out).meta("spec") or "")
    v = np.array([r[table.columns.index("pitch.peak_error_deg")] for r in table.rows if r[2] == "observer"])
    s = statistics(table, campaign)["observer"]["pitch.peak_error_deg"]
    assert s["mean"] == pytest.approx(v.mean()) and s["p95"] == pytest.approx(np.percentile(v, 95)) and s["max"] == v.max()
    pair = next(p for p in paired(table, campaign) if (p["a"], p["b"], p["metric"]) == ("baseline", "observer", "pitch.peak_error_deg"))
    b = np.array([r[table.columns.index("pitch.peak_error_deg")] for r in table.rows if r[2] == "baseline"])
    assert pair["win_rate"] == pytest.approx(np.mean(b < v) + 0.5 * np.mean(b == v))
    assert pair["median_ratio"] == pytest.approx(np.median(b / v))


# ---------------------------------------------------------------------- bad input


def _error(spec: str, tmp_path: Path) -> uamgpr.ParameterError:
    p = tmp_path / "bad.toml"
    p.write_text(spec)
    with pytest.raises(uamgpr.ParameterError) as e:
        Campaign.from_toml(p)
    return e.value


BASE = 'runs = 3\nseed = 1\nscenario = "case1"\ncontrollers = ["baseline"]\n'


@pytest.mark.parametrize(
    "extra,field,line,problem",
    [
        ("colour = 1\n", "colour", 5, "is not a known key"),
        ('[[dispersions]]\npath = "vehicle.mass"\ndist = "uniform"\nlow = 1.0\nhigh = 2.0\nmode = 3\n',
         "dispersions[0].mode", 10, "is not a parameter of uniform"),
        ('[[dispersions]]\npath = "vehicle.mass"\ndist = "normal"\nmean = 1.0\nstd = -0.5\n',
         "dispersions[0].std", 9, "must be > 0"),
        ('[[dispersions]]\npath = "vehicle.mass"\ndist = "uniform"\nlow = 3.0\nhigh = 2.0\n',
         "dispersions[0].high", 9, "must be greater than low"),
        ('[[dispersions]]\npath = "vehicle.mass"\ndist = "uniform"\nlow = "a"\nhigh = 2.0\n',
         "dispersions[0].low", 8, "must be a number"),
        ('[[dispersions]]\npath = "wind.north"\ndist = "uniform"\nlow = 0.0\nhigh = 2.0\n',
         "dispersions[0].path", 6, "is not in the base scenario"),
        ('[[dispersions]]\npath = "vehicle.inertia"\ndist = "uniform"\nlow = 0.0\nhigh = 2.0\n',
         "dispersions[0].path", 6, "not a scalar"),
        ('[[dispersions]]\npath = "vehicle..mass"\ndist = "uniform"\nlow = 0.0\nhigh = 2.0\n',
         "dispersions[0].path", 6, "must be a dotted path"),
        ('[[dispersions]]\npath = "allocation"\ndist = "uniform"\nlow = 0.0\nhigh = 2.0\n',
         "dispersions[0].dist", 7, "draws real numbers"),
        ('[[dispersions]]\npath = "allocation"\ndist = "choice"\nvalues = ["a", 3]\n',
         "dispersions[0].values", 8, "[1] is int"),
        ('[[dispersions]]\npath = "vehicle.mass"\ndist = "gamma"\n',
         "dispersions[0].dist", 7, "must be one of"),
        ('[[dispersions]]\npath = "vehicle.mass"\ndist = "truncnormal"\nmean = 0.0\nstd = 1.0\nlow = 50.0\nhigh = 60.0\n',
         "dispersions[0]", 5, "holds a probability of"),
    ],
)  # fmt: skip
def test_bad_spec_names_key_and_line(tmp_path: Path, extra: str, field: str, line: int, problem: str) -> None:
    e = _error(BASE + extra, tmp_path)
    assert e.field == f"{field} ({tmp_path / 'bad.toml'}, line {line})", e
    assert problem in e.problem


def test_bad_spec_top_level(tmp_path: Path) -> None:
    e = _error(BASE.replace("runs = 3", 'runs = "ten"'), tmp_path)
    assert e.field.startswith("runs (") and "line 1" in e.field and "whole number" in e.problem
    e = _error(BASE.replace('"case1"', '"case9"'), tmp_path)
    assert e.field.startswith("scenario (") and "line 3" in e.field
    e = _error(BASE.replace('"baseline"', '"pid"'), tmp_path)
    assert e.field.startswith("controllers (") and "'pid'" in e.problem
    e = _error(BASE.replace("seed = 1\n", ""), tmp_path)
    assert e.field.startswith("seed") and "is missing" in e.problem


def test_missing_model_file_is_refused_before_flying(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(campaign_run, "_simulate_raw", None)
    spec = BASE.replace('["baseline"]', '["baseline", "gpr"]') + '[models]\nfiles = ["r.json", "p.json", "y.json"]\n'
    e = _error(spec, tmp_path)
    assert e.field == f"models.files ({tmp_path / 'bad.toml'}, line 6)" and "'r.json' is missing" in e.problem


def test_another_campaigns_directory_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = tmp_path / "a.toml"
    a.write_text(BASE)
    assert main(["campaign", "run", str(a), "--out", str(tmp_path / "c")]) == 0
    before = (tmp_path / "c" / C.STORE_NAME).read_bytes()
    b = tmp_path / "b.toml"
    b.write_text(BASE.replace("seed = 1", "seed = 2"))
    capsys.readouterr()
    assert main(["campaign", "run", str(b), "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uamgpr: error: --out") and "holds another campaign" in err and "'seed' is 1 there, 2 here" in err
    assert main(["campaign", "run", str(b), "--out", str(tmp_path / "c"), "--dry-run"]) == 2
    assert (tmp_path / "c" / C.STORE_NAME).read_bytes() == before
    assert len(load_table(tmp_path / "c")) == 3
    # The same campaign with another number of runs is the same campaign.
    assert main(["campaign", "run", str(a), "--out", str(tmp_path / "c"), "--runs", "4"]) == 0


def test_cli_usage_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign", "table", str(tmp_path)]) == 2
    assert "holds no campaign" in capsys.readouterr().err
    a = tmp_path / "a.toml"
    a.write_text(BASE)
    assert main(["campaign", "run", str(a), "--out", str(tmp_path / "c"), "--workers", "0"]) == 2
    assert "--workers: must be >= 1" in capsys.readouterr().err
    assert main(["campaign", "run", str(a), "--out", str(tmp_path / "c")]) == 0
    assert main(["campaign", "replay", str(tmp_path / "c"), "9", "--out", str(tmp_path / "r.npz")]) == 2
    assert "RUN_ID 9 is not stored" in capsys.readouterr().err
    assert main(["campaign", "replay", str(tmp_path / "c"), "0", "--out", str(tmp_path / "r.npz"), "--controller", "gpr"]) == 2
    assert "--controller must be one of this campaign's baseline" in capsys.readouterr().err
    assert not (tmp_path / "r.npz").exists()


def test_spec_round_trip_of_identity(tmp_path: Path) -> None:
    """The stored specification rebuilds the same campaign."""
    spec = tmp_path / "s.toml"
    spec.write_text(C.EXAMPLE_SPEC)
    c = Campaign.from_toml(spec)
    Store.open(tmp_path / "c", c).close()
    store = Store.read(tmp_path / "c")
    assert store.campaign().identity() == c.identity()
    assert json.loads(store.meta("identity") or "") == c.identity()
    store.close()
    assert math.isfinite(c.run_seed(0)) and 0 <= c.run_seed(10**6) < 2**63


def test_progress_bar(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    Campaign.from_toml(BASE).run(None, progress=True)
    err = capsys.readouterr().err
    assert "3/3" in err and "run" in err
    Campaign.from_toml(BASE).run(None)  # stderr is no terminal here: quiet
    assert capsys.readouterr().err == ""


def test_a_store_does_not_need_the_spec_files_again(tmp_path: Path, models_dir: Path) -> None:
    """The base scenario file and model files may move after the campaign: table, replay
    and report read what the store holds."""
    d = tmp_path / "spec"
    d.mkdir()
    uamgpr.scenarios.get("case1").save_toml(d / "base.toml")
    for f in models_dir.iterdir():
        (d / f.name).write_bytes(f.read_bytes())
    spec = d / "s.toml"
    spec.write_text(BASE.replace('"case1"', '"base.toml"').replace('["baseline"]', '["baseline", "gpr"]')
                    + '[models]\nfiles = ["roll.json", "pitch.json", "yaw.json"]\n')  # fmt: skip
    table = Campaign.from_toml(spec).run(tmp_path / "c")
    for f in d.iterdir():
        f.unlink()
    assert load_table(tmp_path / "c") == table
    assert main(["campaign", "replay", str(tmp_path / "c"), "1", "--controller", "gpr", "--out", str(tmp_path / "r.npz")]) == 0


def test_hybrid_flies_in_a_campaign_with_its_structure_models_trained_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``hybrid`` and ``hybrid_indi`` fly the structure-aware models the campaign trains
    once (beside the store, hashed in it): each run's metrics are those of the same
    dispersed scenario flown with models trained independently by
    ``train_structure_models`` on the base scenario; a resumed campaign trains nothing
    again; replay is bit for bit."""
    from uamgpr.campaign.campaign import STRUCTURE
    from uamgpr.learn.controllers import controller_flight
    from uamgpr.learn.training import train_structure_models

    spec = (
        'runs = 3\nseed = 4\nscenario = "case2_plus30"\ncontrollers = ["nominal", "hybrid", "hybrid_indi"]\n'
        "[models]\nseed = 2\n"
        '[[dispersions]]\npath = "disturbance.inertia_error"\ndist = "uniform"\nlow = -0.3\nhigh = 0.3\n'
    )
    said: list[str] = []
    campaign = Campaign.from_toml(spec, runs=2)
    campaign.run(tmp_path / "c", log=said.append)
    assert sum("structure-aware" in s for s in said) == 1
    for axis in ("roll", "pitch", "yaw"):
        assert (tmp_path / "c" / "models" / f"structure_{axis}.json").is_file()
    said.clear()
    table = Campaign.from_toml(spec).run(tmp_path / "c", log=said.append)  # resumed: 1 run more
    assert not any("structure-aware" in s for s in said)
    assert len(table.rows) == 3 * 3 and all(r[table.columns.index("status")] == "ok" for r in table.rows)
    structure = train_structure_models(campaign.base, seed=2)
    store = Store.read(tmp_path / "c")
    stored = store.load_models(STRUCTURE)
    records = list(store.records())
    store.close()
    assert stored is not None
    for rec in records:
        scenario = campaign.scenario(rec.values)
        nominal = campaign_run.nominal_attitude(scenario)
        for c in ("hybrid", "hybrid_indi"):
            fly, est = controller_flight(c, scenario, structure_models=structure)
            assert fly_metrics(fly, est, nominal) == rec.results[c]["metrics"]
    assert main(["campaign", "replay", str(tmp_path / "c"), "2", "--controller", "hybrid_indi",
                 "--out", str(tmp_path / "r.npz")]) == 0  # fmt: skip
    assert "metrics identical to the campaign's record" in capsys.readouterr().out


def test_paired_ratios_floor_noise_level_values() -> None:
    """Issue 22: two steady errors of 1e-10 and 1e-12 deg are both numerical noise: their
    ratio is 1, not 100; above the floor the ratio is the plain one."""
    from uamgpr.campaign.report import RATIO_FLOOR_DEG, paired
    from uamgpr.campaign.table import CampaignTable

    c = Campaign.from_toml(BASE.replace('["baseline"]', '["baseline", "observer"]'))
    cols = ("run_id", "seed", "controller", "status", "error", "roll.steady_state_error_deg")
    values = {"baseline": [1e-10, 2.0, 0.5], "observer": [1e-12, 1.0, 2e-4]}
    rows = [(k, 0, ctrl, "ok", "", v[k]) for ctrl, v in values.items() for k in range(3)]
    pair = next(p for p in paired(CampaignTable(cols, rows), c) if p["metric"] == "roll.steady_state_error_deg")
    ratios = np.array([1.0, 2.0, 0.5 / RATIO_FLOOR_DEG])
    assert pair["median_ratio"] == pytest.approx(np.median(ratios))
    assert pair["p95_ratio"] == pytest.approx(np.percentile(ratios, 95))
