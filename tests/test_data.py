"""uamgpr.data: the paper's training data, and the GP fitted on case 1 recovering the
constant disturbance."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from uamgpr import Disturbance
from uamgpr.data import DEFAULT_FEATURES, paper_dataset
from uamgpr.errors import ParameterError
from uamgpr.gp import GaussianProcess, GPConvergenceWarning

D_CASE1 = np.radians([50.0, 50.0, 0.0])


@pytest.fixture(scope="module")
def case1():  # type: ignore[no-untyped-def]
    # Speed is measured in benches/, not asserted here.
    return paper_dataset(Disturbance.constant_deg(50, 50, 0), seed=3), None


def test_shapes_and_coverage(case1) -> None:  # type: ignore[no-untyped-def]
    ds, _ = case1
    for a, axis in zip(ds, ("roll", "pitch", "yaw")):
        assert a.axis == axis and a.features == DEFAULT_FEATURES
        assert a.X.shape == (50, 7) and a.y.shape == (50,) and np.all(np.isfinite(a.X))
        assert np.all(np.diff(a.t) > 0)
    # The commands cover ±30 deg on every axis (stratified: one per 7.5 deg slice).
    cmd = np.degrees(ds.flight.command)
    assert np.all(np.abs(cmd) <= 30.0 + 1e-9)
    assert np.all(cmd.max(axis=0) > 22.5) and np.all(cmd.min(axis=0) < -22.5)
    # The axis command column is that axis's Euler command.
    assert np.array_equal(ds.pitch.X[:, 6], ds.flight.command[np.searchsorted(ds.flight.t, ds.pitch.t), 1])


def test_targets_are_the_disturbance(case1) -> None:  # type: ignore[no-untyped-def]
    """With model = plant (case 1) eq. 41 gives the disturbance itself, up to the
    differentiation error (actuator lag modelled): well below 0.1 deg/s²."""
    ds, _ = case1
    for a, d in zip(ds, D_CASE1):
        assert np.allclose(a.disturbance, d)
        assert np.max(np.abs(a.y - d)) < math.radians(0.1), a.axis


def test_without_actuator_model_targets_are_worse() -> None:
    # The lag matters in the transients, so sample the whole flight (settle=0).
    lag = paper_dataset(Disturbance.constant_deg(50, 50, 0), seed=3, actuator_model=False, n_points=400, settle=0.0)
    assert np.max(np.abs(lag.roll.y - D_CASE1[0])) > math.radians(1.0)


def test_gp_recovers_case1_disturbance(case1) -> None:  # type: ignore[no-untyped-def]
    """Within 1 % of 50 deg/s² in roll and pitch over the training region (the training
    inputs and random points in their bounding box). Yaw: the true value is 0, so a
    relative tolerance is meaningless; the absolute tolerance is the same 0.5 deg/s²
    (1 % of the roll/pitch disturbance), the accuracy the compensation needs."""
    ds, _ = case1
    rng = np.random.default_rng(0)
    for a, d in zip(ds, D_CASE1):
        with warnings.catch_warnings():
            # Nearly constant targets leave some length scales at their upper bound.
            warnings.simplefilter("ignore", GPConvergenceWarning)
            gp = GaussianProcess("ard", n_restarts=1, seed=0).fit(a.X, a.y)
        lo, hi = a.X.min(axis=0), a.X.max(axis=0)
        Q = np.vstack([a.X, rng.uniform(lo, hi, (200, a.X.shape[1]))])
        err = np.max(np.abs(gp.predict(Q) - d))
        assert err < 0.01 * math.radians(50.0), (a.axis, math.degrees(err))


def test_features_gyro_noise_and_errors() -> None:
    ds = paper_dataset(seed=1, n_points=20, features=("p", "q", "r", "command"), gyro_noise_std=1e-4, record_hz=200.0)
    assert ds.roll.X.shape == (20, 4) and ds["yaw"].features == ("p", "q", "r", "command")
    again = paper_dataset(seed=1, n_points=20, features=("p", "q", "r", "command"), gyro_noise_std=1e-4, record_hz=200.0)
    assert np.array_equal(ds.roll.y, again.roll.y)  # seeded
    with pytest.raises(ParameterError, match="features"):
        paper_dataset(features=("speed",))
    with pytest.raises(ParameterError, match="record_hz"):
        paper_dataset(record_hz=300.0)
    with pytest.raises(ParameterError, match="fewer than n_points"):
        paper_dataset(n_points=10_000, n_steps=1, hold=0.5, settle=0.0)
    with pytest.raises(ParameterError, match="settle"):
        paper_dataset(hold=2.0, settle=2.0)
