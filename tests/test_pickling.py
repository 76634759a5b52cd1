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
