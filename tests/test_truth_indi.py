"""The floor and the classical comparator of issue 18 from Python: the ``truth`` estimator
(the plant's lumped disturbance handed over each step), ``indi`` (INDI's estimate), and the
disturbance-free reference flight of ``nominal``.

The core's tests (``crates/uam-core/tests/truth.rs``, ``indi.rs``) check them against
closed forms; here: the bindings, the registry, and what a user sees."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import uamgpr
from uamgpr.learn.controllers import CONTROLLERS, ESTIMATING, INDI_CUTOFF_HZ, controller_flight
from uamgpr.learn.training import train_structure_models
from uamgpr.reproduce import run_case
from uamgpr.study.classical import flight_figures, gap_closed
from uamgpr.study.survey import survey_scenario

NAMED = uamgpr.scenarios.names()


@pytest.mark.parametrize("name", ["turbulence", "cg_offset", "rotor_failure_midflight", "payload_drop"])
def test_truth_is_the_recorded_disturbance_sample_by_sample(name: str) -> None:
    sc = uamgpr.scenarios.get(name).with_(duration=6.0)  # past the payload's release at 5 s
    flight = uamgpr.simulate(sc, uamgpr.Estimator.truth())
    np.testing.assert_array_equal(flight.estimate, flight.disturbance)
    assert np.abs(flight.disturbance).max() > 0.01, "the scenario should disturb the vehicle"


@pytest.mark.parametrize("delay", [1, 3])
def test_a_delayed_truth_is_the_disturbance_recorded_delay_steps_before(delay: int) -> None:
    sc = uamgpr.scenarios.get("gust").with_(duration=3.0)
    flight = uamgpr.simulate(sc, uamgpr.Estimator.truth(delay_steps=delay))
    np.testing.assert_array_equal(flight.estimate[delay:], flight.disturbance[:-delay])
    np.testing.assert_array_equal(flight.estimate[:delay], 0.0)
    assert np.abs(np.diff(flight.disturbance, axis=0)).max() > 0.0, "the gust should change the disturbance"
    delayed = uamgpr.Estimator.truth(delay_steps=delay)
    assert pickle.loads(pickle.dumps(delayed)) == delayed != uamgpr.Estimator.truth()
    with pytest.raises(uamgpr.ParameterError, match="delay_steps must be a whole number within 0..16"):
        uamgpr.Estimator.truth(delay_steps=17)


def test_after_the_allocators_notice_of_a_failure_there_is_nothing_to_learn() -> None:
    # Rotor 1 fails at 3 s and the allocator is told 0.2 s later. From then on the
    # autopilot's model (rotor 1 failed) is the plant, so the lumped disturbance is zero to
    # the last bit, as it is all along when the failure is known from the start; before
    # the notice the model still counts on rotor 1's moment. Issue 18's target "after
    # detection" has nothing to close (benches/learnable_gap.py).
    sc = uamgpr.scenarios.get("rotor_failure_midflight").with_(duration=5.0, sensors=uamgpr.Sensors.adis16470(seed=1))
    (fault,) = sc.events
    flight = uamgpr.simulate(sc, uamgpr.Estimator.truth())
    t, d = flight.t, np.abs(flight.disturbance).max(axis=1)
    notice = fault.time + fault.detection_delay
    unaware = (t >= fault.time) & (t < notice - 1e-9)
    assert d[unaware].min() > 1.0  # rad/s²: an eighth of the thrust missing on one side
    np.testing.assert_array_equal(d[~unaware], 0.0)
    known = uamgpr.simulate(uamgpr.scenarios.get("rotor_failure").with_(duration=5.0), uamgpr.Estimator.truth())
    np.testing.assert_array_equal(known.disturbance, 0.0)


def test_truth_outside_a_simulator_names_what_is_missing() -> None:
    ap = uamgpr.Autopilot(uamgpr.VehicleParams())
    zero = [0.0, 0.0, 0.0]
    with pytest.raises(uamgpr.ParameterError) as info:
        ap.step(zero, zero, zero, zero, estimator=uamgpr.Estimator.truth(), dt=1e-3)
    # The caller gave no true disturbance to miss: the choice of estimator is what to fix.
    assert info.value.field == "estimator"
    assert "needs the true disturbance that only a simulation knows" in str(info.value)


@pytest.mark.parametrize("name", NAMED)
def test_the_disturbance_free_flight_has_nothing_disturbing_it(name: str) -> None:
    # The model's own vehicle, perfectly measured: the lumped disturbance its model sees is
    # zero to rounding and the measurement is the truth.
    sc = uamgpr.scenarios.get(name).with_(duration=3.0)
    fly, est = controller_flight("nominal", sc)
    assert est is None
    flight = uamgpr.simulate(fly)
    assert np.abs(flight.disturbance).max() < 1e-9
    np.testing.assert_array_equal(flight.measured_rates, flight.rates)
    np.testing.assert_array_equal(flight.wind, 0.0)
    np.testing.assert_array_equal(flight.command, uamgpr.simulate(sc).command)


def test_indi_binding_checks_and_pickles() -> None:
    v = uamgpr.VehicleParams()
    with pytest.raises(uamgpr.ParameterError) as info:
        uamgpr.Estimator.indi(v, 1e-3, cutoff_hz=500.0)
    assert info.value.field == "cutoff_hz"
    with pytest.raises(uamgpr.ParameterError) as info:
        uamgpr.Estimator.indi(v, -1e-3)
    assert info.value.field == "dt"
    # Designed for 1 kHz, stepped at 500 Hz: refused, not silently mis-filtered.
    sc = uamgpr.scenarios.get("case1").with_(duration=0.1)
    with pytest.raises(uamgpr.ParameterError) as run:
        uamgpr.simulate(sc.with_(rate_hz=500.0), uamgpr.Estimator.indi(v, 1e-3))
    assert run.value.field == "dt" and "configured" in str(run.value)
    indi = uamgpr.Estimator.indi(v, 1e-3)
    again = pickle.loads(pickle.dumps(indi))
    np.testing.assert_array_equal(uamgpr.simulate(sc, again).estimate, uamgpr.simulate(sc, indi).estimate)
    truth = pickle.loads(pickle.dumps(uamgpr.Estimator.truth()))
    assert truth.kind == "truth"


def test_indi_removes_case1s_bias_and_tracks_a_gust_closer_than_the_fast_observer() -> None:
    sc = uamgpr.scenarios.get("case1")
    m = run_case(sc, controllers=("nominal", "baseline", "indi", "truth"))
    for axis in ("roll", "pitch"):
        assert m.metrics["baseline"][axis]["steady_state_error_deg"] > 2.0
        assert m.metrics["indi"][axis]["steady_state_error_deg"] < 1e-6
    # A gust changes faster than a 30/s observer follows; INDI's 50 Hz filter follows it.
    g = run_case("gust", controllers=("nominal", "observer_fast", "indi"))
    for axis in ("roll", "pitch"):
        fast = g.metrics["observer_fast"][axis]["estimate_rmse_degs2"]
        assert g.metrics["indi"][axis]["estimate_rmse_degs2"] < 0.5 * fast


def test_the_registry_flies_truth_and_indi_everywhere() -> None:
    assert {"truth", "indi"} <= set(CONTROLLERS) and {"truth", "indi"} <= set(ESTIMATING)
    assert INDI_CUTOFF_HZ == uamgpr._core.DEFAULT_INDI_CUTOFF_HZ
    for name in ("sensor_noise", "rotor_failure"):
        case = run_case(name, controllers=("nominal", "indi", "truth"))
        for c in ("indi", "truth"):
            assert case.metrics[c]["roll"]["rmse_vs_disturbance_free_deg"] < 1.0, (name, c)


def test_hybrid_indi_reaches_the_truth_floor_where_the_disturbance_follows_the_moment() -> None:
    # Case 2 at −30 % inertia: the lumped disturbance is d + M (1/I − 1/Î), a function of
    # the acting moment that the structure-aware GP learns offline; INDI takes the rest. The
    # hybrid with INDI on the residual flies within 5 % of truth, where INDI alone does not
    # (and the hybrid with the 30/s observer is further off).
    case = run_case("case2_minus30", controllers=("nominal", "indi", "hybrid", "hybrid_indi", "truth"))
    m = case.metrics
    for axis in ("roll", "pitch"):
        floor = m["truth"][axis]["rmse_vs_disturbance_free_deg"]
        assert m["hybrid_indi"][axis]["rmse_vs_disturbance_free_deg"] < 1.05 * floor, axis
        assert m["indi"][axis]["rmse_vs_disturbance_free_deg"] > 1.1 * floor, axis
        assert m["hybrid"][axis]["rmse_vs_disturbance_free_deg"] > m["indi"][axis]["rmse_vs_disturbance_free_deg"]
    # It pickles as the others do, and flies the same after the round trip.
    sc = case.scenario.with_(duration=1.0)
    structured = train_structure_models(sc, seed=0)
    _, est = controller_flight("hybrid_indi", sc, case.models, structure_models=structured)
    assert est is not None and est.kind == "hybrid_indi"
    again = pickle.loads(pickle.dumps(est))
    np.testing.assert_array_equal(uamgpr.simulate(sc, again).estimate, uamgpr.simulate(sc, est).estimate)


def test_online_indi_learns_beside_indi_checks_its_arguments_and_pickles() -> None:
    """The learner with INDI as its fallback (issue 18, item 4; benches/online_indi.py
    measures it against INDI): it flies, learns (its window inserts points in case 1,
    whose d the zero-disturbance models do not know), its learnt feed-forward stays within
    its targets (the estimate stays within the range the plant's true disturbance spans),
    and it is refused by name on a bad argument."""
    from uamgpr.learn.features import DEFAULT_FEATURES
    from uamgpr.study.reproduce import case_models

    sc = uamgpr.scenarios.get("case1").with_(duration=4.0, disturbance=uamgpr.Disturbance((0.0, 0.0, 0.0)))
    _, models, _ = case_models(sc, seed=0, n_restarts=1, structure=False)  # the undisturbed vehicle
    cores = [m.to_core() for m in models]
    flown = uamgpr.scenarios.get("case1").with_(duration=4.0)
    est = uamgpr.Estimator.online_indi(cores, list(DEFAULT_FEATURES), flown.vehicle, 1e-3, error_threshold=0.02,
                                       min_interval=0.02, max_rate=0.01)  # fmt: skip
    assert est.kind == "online_indi"
    flight = uamgpr.simulate(flown, est)
    d = flight.disturbance[100:]
    for axis in range(2):
        lo, hi = d[:, axis].min(), d[:, axis].max()
        span = hi - lo + 1e-3
        assert lo - span <= flight.estimate[100:, axis].min() and flight.estimate[100:, axis].max() <= hi + span
    # Stepped by hand it learns: the window takes points where the GP is wrong.
    ap = flown.autopilot()
    for k in range(len(flight.t)):
        ap.step(flight.measured_euler[k], flight.measured_rates[k], flight.velocity[k], flight.command[k],
                estimator=est, dt=1e-3, time=flight.t[k])  # fmt: skip
    assert sum(est.learning_stats()["inserted"]) > 0
    again = pickle.loads(pickle.dumps(est))
    assert again == est
    np.testing.assert_array_equal(uamgpr.simulate(flown, again).estimate, flight.estimate)
    for kw, field in (({"window": 0}, "window"), ({"removal": "random"}, "removal"), ({"cutoff_hz": 600.0}, "cutoff_hz"),
                      ({"max_rate": float("nan")}, "max_rate"), ({"window": 10}, "window")):  # fmt: skip
        with pytest.raises(uamgpr.ParameterError) as info:
            uamgpr.Estimator.online_indi(cores, list(DEFAULT_FEATURES), flown.vehicle, 1e-3, **kw)  # type: ignore[arg-type]
        assert info.value.field == field


def test_beside_the_truth_indi_answers_the_sensor_noise_as_indi_alone_does() -> None:
    # truth_indi: the true lumped disturbance as the feed-forward, INDI on the residual (the
    # structure of hybrid_indi with a perfect learner). Its estimate less the recorded
    # disturbance is INDI's part. With perfect sensors there is nothing left for INDI: a
    # small fraction of the disturbance (a finite-differenced gyro against a modelled rotor
    # lag). With the sensor models on, INDI's part is its answer to the noise, and INDI is
    # linear in what it filters: it is that of INDI alone, whose estimate of the whole
    # disturbance errs by the same noise (benches/learnable_gap.py, docs/survey.md).
    base = uamgpr.scenarios.get("cg_offset").with_(duration=5.0)
    for sensors in (None, uamgpr.Sensors.adis16470(seed=1)):
        sc = base.with_(sensors=sensors)
        dt = 1.0 / sc.rate_hz
        beside = uamgpr.simulate(sc, uamgpr.Estimator.truth_indi(sc.vehicle, dt))
        alone = uamgpr.simulate(sc, uamgpr.Estimator.indi(sc.vehicle, dt))
        settled = beside.t >= 0.05  # past INDI's filter's start from zero
        residual = np.sqrt(np.mean((beside.estimate - beside.disturbance)[settled] ** 2, axis=0))[:2]
        error = np.sqrt(np.mean((alone.estimate - alone.disturbance)[settled] ** 2, axis=0))[:2]
        largest = np.abs(beside.disturbance).max()
        assert largest > 1.0  # rad/s²: the CG offset's moment
        if sensors is None:
            assert residual.max() < 1e-4 * largest, residual
            assert np.all(error > 5.0 * residual), (error, residual)
        else:
            np.testing.assert_allclose(residual, error, rtol=1e-2)
            assert residual.min() > 0.1  # rad/s²: the gyro noise, differentiated and filtered


def test_truth_indi_binding_checks_and_pickles() -> None:
    v = uamgpr.VehicleParams()
    for kwargs, field in (({"cutoff_hz": 500.0}, "cutoff_hz"), ({"cutoff_hz": math.nan}, "cutoff_hz")):
        with pytest.raises(uamgpr.ParameterError) as info:
            uamgpr.Estimator.truth_indi(v, 1e-3, **kwargs)
        assert info.value.field == field
    with pytest.raises(uamgpr.ParameterError) as info:
        uamgpr.Estimator.truth_indi(v, 0.0)
    assert info.value.field == "dt"
    est = uamgpr.Estimator.truth_indi(v, 1e-3, cutoff_hz=30.0)
    again = pickle.loads(pickle.dumps(est))
    assert again.kind == "truth_indi" and again == est != uamgpr.Estimator.truth_indi(v, 1e-3)
    sc = uamgpr.scenarios.get("cg_offset").with_(duration=0.2)
    np.testing.assert_array_equal(uamgpr.simulate(sc, again).estimate, uamgpr.simulate(sc, est).estimate)
    # A flight computer has no truth: stepped outside a simulator it is refused by name.
    ap = uamgpr.Autopilot(v)
    zero = [0.0, 0.0, 0.0]
    with pytest.raises(uamgpr.ParameterError) as refused:
        ap.step(zero, zero, zero, zero, estimator=est, dt=1e-3)
    assert refused.value.field == "estimator"


def test_with_a_cg_offset_a_perfect_learner_beside_indi_closes_less_than_half_the_gap() -> None:
    # Issue 18's target of half the gap between INDI and truth, in cg_offset as the survey
    # flies it (sensors on, seeds 0-9): even the true disturbance as the feed-forward, with
    # INDI on the residual as hybrid_indi has it, leaves INDI's answer to the sensor noise in
    # the estimate, and closes less than 0.4 of the gap at any seed (measured: 0.17-0.34, a
    # quarter as the median); hybrid_indi, with its learnt GP, closes 0.25 (docs/survey.md).
    closed = []
    for seed in range(10):
        sc = survey_scenario("cg_offset", seed)
        nominal = uamgpr.simulate(controller_flight("nominal", sc)[0])
        rmse = {k: flight_figures(uamgpr.simulate(*controller_flight(k, sc)), nominal, True)["rmse_deg"]
                for k in ("indi", "truth")}  # fmt: skip
        perfect = uamgpr.simulate(sc, uamgpr.Estimator.truth_indi(sc.vehicle, 1.0 / sc.rate_hz, INDI_CUTOFF_HZ))
        g = gap_closed(flight_figures(perfect, nominal, True)["rmse_deg"], rmse["indi"], rmse["truth"])
        if not math.isnan(g):  # a seed whose INDI is within 1 % of truth has no gap
            closed.append(g)
    assert len(closed) >= 5
    assert max(closed) < 0.4 and float(np.median(closed)) < 0.3, closed
