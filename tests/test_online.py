"""The hybrid (GP + observer) and online (learning) estimators from Python: stepped by hand
they reproduce the core's closed loop, they pickle and compare by value, they learn, and
bad settings get errors that name the field."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

import uamgpr
from uamgpr import _core
from uamgpr.data import DEFAULT_FEATURES, STRUCTURE_FEATURES, paper_dataset
from uamgpr.gp import GaussianProcess


@pytest.fixture(scope="module")
def models() -> list[_core.CoreGaussianProcess]:
    ds = paper_dataset(uamgpr.Disturbance.constant_deg(50, 50, 0), n_points=40, seed=1, n_steps=4)
    return [GaussianProcess(n_restarts=0, seed=i).fit(a.X, a.y).to_core() for i, a in enumerate(ds)]


def _online(models: list[_core.CoreGaussianProcess], **kw: object) -> _core.Estimator:
    return _core.Estimator.online(models, list(DEFAULT_FEATURES), uamgpr.VehicleParams(), **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize("kind", ["hybrid", "online"])
def test_stepping_by_hand_reproduces_simulate(models: list[_core.CoreGaussianProcess], kind: str) -> None:
    sc = uamgpr.scenarios.get("case1").with_(duration=2.0)
    est = (
        _core.Estimator.hybrid(models, list(DEFAULT_FEATURES), sc.vehicle)
        if kind == "hybrid"
        else _online(models, window=60, error_threshold=0.0, min_interval=0.0, max_rate=1e9)
    )
    flight = uamgpr.simulate(sc, est)
    ap = sc.autopilot()
    dt = 1.0 / sc.rate_hz
    for k in range(len(flight.t)):
        m = (flight.measured_euler[k], flight.measured_rates[k], flight.velocity[k], flight.command[k])
        again = est.estimate(*m, time=flight.t[k])
        out = ap.step(*m, estimator=est, dt=dt, time=flight.t[k])
        np.testing.assert_array_equal(out.estimate, flight.estimate[k])
        np.testing.assert_array_equal(again[0], out.estimate)
        np.testing.assert_array_equal(out.throttle, flight.throttle[k])
    stats = est.learning_stats()
    if kind == "online":
        # Every step inserted a point on every axis; the window of 60 then slid.
        assert stats["inserted"] == [len(flight.t)] * 3
        assert stats["removed"] == [len(flight.t) - 20] * 3
        assert stats["refused"] == [0, 0, 0]
        # The flight reports what its own copy of the learner did: the hand-stepped counts.
        assert flight.learning == {k: tuple(v) for k, v in stats.items()}
    else:
        assert stats == {"inserted": [0, 0, 0], "removed": [0, 0, 0], "refused": [0, 0, 0], "forgotten": [0, 0, 0]}
        assert flight.learning is None  # it does not learn


def test_the_hybrid_far_from_its_data_is_the_observer() -> None:
    # GPs whose inputs all matter (unit length scales on data in [-1, 1]^7), queried 60
    # input units away: the posterior variance is the prior's, the weight 0, the
    # feed-forward the prior mean (0 here), and the hybrid's estimate the observer's.
    rng = np.random.default_rng(4)
    X = rng.uniform(-1, 1, (30, 7))
    # Centred targets: the prior mean m₀ the hybrid falls back to far from the data is 0.
    targets = [np.sin(X @ rng.normal(size=7)) for _ in range(3)]
    cores = [GaussianProcess(optimize=False).fit(X, y - y.mean()).to_core() for y in targets]
    sc = uamgpr.scenarios.get("case1").with_(duration=1.0)
    observer = _core.Estimator.observer(sc.vehicle, [30.0, 30.0, 30.0])
    hybrid = _core.Estimator.hybrid(cores, list(DEFAULT_FEATURES), sc.vehicle, [30.0, 30.0, 30.0])
    zero = np.zeros(3)
    far = np.array([60.0, 60.0, 60.0])
    for est in (observer, hybrid):
        est.reset()
    for k in range(200):
        rates = np.array([0.8, 0.8, 0.0]) * k * 1e-3
        a = observer.estimate(zero, rates, far, zero, time=k * 1e-3)
        b = hybrid.estimate(zero, rates, far, zero, time=k * 1e-3)
        np.testing.assert_allclose(b[0], a[0], rtol=0, atol=1e-9)
        observer.update(zero, 1e-3)
        hybrid.update(zero, 1e-3)


def test_estimators_pickle_and_compare_by_value(models: list[_core.CoreGaussianProcess]) -> None:
    v = uamgpr.VehicleParams()
    for est in (
        _core.Estimator.hybrid(models, list(DEFAULT_FEATURES), v),
        _online(models, window=80, removal="oldest"),
        _online(models, max_age=1.5),
        _online(models, max_age=float("inf")),
        _core.Estimator.gpr(models, list(DEFAULT_FEATURES), actuator_time_constant=0.01),
        _core.Estimator.observer(v),
    ):
        back = pickle.loads(pickle.dumps(est))
        assert back == est and back.kind == est.kind
    assert _core.Estimator.observer(v) != _core.Estimator.observer(v, [30.0, 30.0, 30.0])
    assert _online(models, window=80) != _online(models, window=81)
    assert _online(models, max_age=1.5) != _online(models, max_age=2.0)
    assert _online(models) == _online(models, max_age=float("inf"))
    assert models[0] == pickle.loads(pickle.dumps(models[0])) and models[0] != models[1]


def test_structure_features_reach_the_core() -> None:
    ds = paper_dataset(uamgpr.Disturbance.constant_deg(50, 50, 0, inertia_error=0.3), n_points=60, seed=2,
                       n_steps=4, features=STRUCTURE_FEATURES, settle=0.0)  # fmt: skip
    cores = [GaussianProcess(n_restarts=0, seed=i).fit(a.X, a.y).to_core() for i, a in enumerate(ds)]
    assert all(c.d == len(STRUCTURE_FEATURES) for c in cores)
    sc = uamgpr.scenarios.get("case2_plus30").with_(duration=2.0)
    flight = uamgpr.simulate(sc, _core.Estimator.hybrid(cores, list(STRUCTURE_FEATURES), sc.vehicle))
    assert np.isfinite(flight.estimate).all()


@pytest.mark.parametrize(
    ("kwargs", "field", "message"),
    [
        ({"window": 0}, "window", "within 1..255"),
        ({"window": 256}, "window", "within 1..255"),
        ({"window": 10}, "window", "smaller than the 40 points the models hold"),
        ({"window": 2.5}, "window", "whole number"),
        ({"error_threshold": float("nan")}, "error_threshold", "NaN"),
        ({"error_threshold": -1.0}, "error_threshold", "negative"),
        ({"variance_threshold": -1.0}, "variance_threshold", "negative"),
        ({"min_interval": float("nan")}, "min_interval", "NaN"),
        ({"max_rate": -0.1}, "max_rate", "negative"),
        ({"max_age": 0.0}, "max_age", "strictly positive"),
        ({"max_age": float("nan")}, "max_age", "NaN"),
        ({"removal": "random"}, "removal", "'oldest' or 'nearest'"),
    ],
)
def test_bad_learning_settings_name_the_field(
    models: list[_core.CoreGaussianProcess], kwargs: dict[str, object], field: str, message: str
) -> None:
    with pytest.raises(uamgpr.ParameterError) as info:
        _online(models, **kwargs)
    assert info.value.field == field and message in str(info.value), str(info.value)


def test_bad_features_name_the_field(models: list[_core.CoreGaussianProcess]) -> None:
    v = uamgpr.VehicleParams()
    with pytest.raises(uamgpr.ParameterError, match='unknown feature "speed"') as info:
        _core.Estimator.hybrid(models, ["speed", *DEFAULT_FEATURES[1:]], v)
    assert info.value.field == "features"
    with pytest.raises(uamgpr.ParameterError, match="names 6 inputs but the models have") as info:
        _core.Estimator.hybrid(models, list(DEFAULT_FEATURES[:6]), v)
    with pytest.raises(uamgpr.ParameterError, match="three models"):
        _core.Estimator.hybrid(models[:2], list(DEFAULT_FEATURES), v)


def test_a_learners_counts_are_saved_with_its_flight(models: list[_core.CoreGaussianProcess], tmp_path: Path) -> None:
    sc = uamgpr.scenarios.get("case1").with_(duration=0.5)
    flight = uamgpr.simulate(sc, _online(models, window=60, error_threshold=0.0, min_interval=0.1, max_rate=1e9))
    # One check per axis every 0.1 s over 0.5 s (t = 0, 0.1, ..., 0.4), each inserting.
    assert flight.learning == {"inserted": (5, 5, 5), "removed": (0, 0, 0), "refused": (0, 0, 0), "forgotten": (0, 0, 0)}
    saved = np.load(flight.save(tmp_path / "f.npz"))
    np.testing.assert_array_equal(saved["learning"], [[5, 5, 5], [0, 0, 0], [0, 0, 0], [0, 0, 0]])
    plain = uamgpr.simulate(sc)
    assert plain.learning is None and "learning" not in np.load(plain.save(tmp_path / "p.npz"))
    # Forgetting at 0.15 s: at the checks of t = 0.2, 0.3 and 0.4 s the point learnt two
    # checks before (0.2 s old) goes, one per check; the points of 0.3 and 0.4 s stay.
    forgetful = uamgpr.simulate(sc, _online(models, window=60, error_threshold=0.0, min_interval=0.1, max_rate=1e9,
                                            max_age=0.15))  # fmt: skip
    assert forgetful.learning is not None
    assert forgetful.learning["inserted"] == (5, 5, 5) and forgetful.learning["forgotten"] == (3, 3, 3)
    assert forgetful.learning["removed"] == (0, 0, 0)
