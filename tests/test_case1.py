"""The paper's case 1 without compensation, against NOTES.md's analytic bias."""

from __future__ import annotations

import numpy as np

import uamgpr


def test_case1_bias_is_tau_outer_tau_inner_d() -> None:
    result = uamgpr.simulate(uamgpr.scenarios.get("case1"))
    last = result.t > result.t[-1] - 1.0
    bias = np.degrees(result.euler[last] - result.command[last]).mean(axis=0)
    # τ_outer τ_inner d = 0.5 · 0.1 · 50 = 2.5 deg (NOTES.md); the exact nonlinear
    # equilibrium of the pitch loop is 2.5 cos φ = 2.44 deg, within the paper's ±0.1.
    assert abs(bias[0] - 2.5) <= 0.1
    assert abs(bias[1] - 2.5) <= 0.1
    assert abs(bias[1] - 2.5 * np.cos(np.radians(12.5))) < 0.01
    assert abs(bias[2]) < 0.01
    # The logged disturbance is the injected one (plant and model agree in case 1).
    np.testing.assert_allclose(result.disturbance, np.broadcast_to(np.radians([50.0, 50.0, 0.0]), result.disturbance.shape), atol=1e-9)


def test_nominal_case1_tracks_without_bias() -> None:
    result = uamgpr.simulate(uamgpr.scenarios.get("case1_nominal"))
    err = np.degrees(result.euler[-1] - result.command[-1])
    assert np.abs(err).max() < 1e-3


def test_case2_inertia_error_shows_in_the_logged_disturbance() -> None:
    # The model sees d_eff = ω̇ − M/I_model. At rest the rotors must hold M = −I_plant d,
    # so d_eff = (I_plant/I_model) d = 1.3 d: the lumped disturbance an estimator must learn.
    result = uamgpr.simulate(uamgpr.scenarios.get("case2_plus30"))
    before_next_step = (result.t > 4.0) & (result.t < 5.0)
    np.testing.assert_allclose(
        result.disturbance[before_next_step].mean(axis=0), 1.3 * np.radians([50.0, 50.0, 0.0]), atol=1e-3
    )
