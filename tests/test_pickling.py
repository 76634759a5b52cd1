"""Configuration and models pickle (for process pools and Dask) and compare by value."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import uamgpr


@pytest.mark.parametrize("name", uamgpr.scenarios.names())
def test_named_scenarios_pickle_and_fly_the_same(name: str) -> None:
    sc = uamgpr.scenarios.get(name).with_(duration=0.5)
    back = pickle.loads(pickle.dumps(sc))
    assert back == sc and back is not sc
    np.testing.assert_array_equal(uamgpr.simulate(back).euler, uamgpr.simulate(sc).euler)


def test_parameters_compare_by_value() -> None:
    assert uamgpr.AutopilotGains() == uamgpr.AutopilotGains()
    assert uamgpr.AutopilotGains(tau_inner=(0.1, 0.1, 0.2)) != uamgpr.AutopilotGains()
    p = uamgpr.VehicleParams(mass=300.0, inertia=(41, 242, 223))
    assert pickle.loads(pickle.dumps(p)) == p and p != uamgpr.VehicleParams()
    g = uamgpr.AutopilotGains(tau_outer=(0.4, 0.5, 0.6))
    assert pickle.loads(pickle.dumps(g)) == g


def test_a_fitted_gaussian_process_pickles_with_its_posterior() -> None:
    data = uamgpr.data.paper_dataset(uamgpr.Disturbance.constant_deg(50, 50, 0), seed=3)
    gp = uamgpr.GaussianProcess(seed=3).fit(data.pitch.X, data.pitch.y)
    back = pickle.loads(pickle.dumps(gp))
    assert back == gp
    mean, std = gp.predict(data.roll.X, return_std=True)
    mean2, std2 = back.predict(data.roll.X, return_std=True)
    np.testing.assert_array_equal(mean, mean2)
    np.testing.assert_array_equal(std, std2)
    assert uamgpr.GaussianProcess(seed=3).fit(data.roll.X, data.roll.y) != gp
    assert pickle.loads(pickle.dumps(uamgpr.GaussianProcess(n_restarts=2))) == uamgpr.GaussianProcess(n_restarts=2)


def test_estimators_and_core_models_pickle_and_fly_the_same() -> None:
    from uamgpr.reproduce import gpr_estimator, train_models

    sc = uamgpr.scenarios.get("case1").with_(duration=1.0)
    ds = uamgpr.data.paper_dataset(sc.disturbance, seed=1)
    models = train_models(ds, seed=1)
    estimators = [
        uamgpr.Estimator.none(),
        uamgpr.Estimator.oracle([0.8, 0.8, 0.0]),
        uamgpr.Estimator.observer(sc.vehicle, [30.0, 20.0, 10.0]),
        gpr_estimator(models, ds.roll.features),
    ]
    for est in estimators:
        back = pickle.loads(pickle.dumps(est))
        assert back.kind == est.kind
        np.testing.assert_array_equal(uamgpr.simulate(sc, back).estimate, uamgpr.simulate(sc, est).estimate)
    for dtype in ("float64", "float32"):
        core = models[2].to_core(dtype)  # type: ignore[arg-type]
        back_core = pickle.loads(pickle.dumps(core))
        assert back_core.dtype == dtype
        np.testing.assert_array_equal(back_core.predict(ds.yaw.X, return_std=True)[1], core.predict(ds.yaw.X, return_std=True)[1])
    # A corrupted part is refused by the core's from_parts.
    rebuild, (dtype_name, parts) = models[0].to_core().__reduce__()
    parts["alpha"] = [float("nan")] * 50
    with pytest.raises(uamgpr.ParameterError, match="alpha"):
        rebuild(dtype_name, parts)
