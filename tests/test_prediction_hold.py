"""The GP's prediction held between prediction steps (issue 19) from Python: the
controllers' defaults reach the flight (the estimate changes only every
``GP_PREDICTION_INTERVAL`` steps, the variance every ``GP_VARIANCE_INTERVAL``), every
GP estimator refuses a bad interval by name, and a held estimator pickles with its
intervals. The hold's arithmetic (every k-th step bit for bit the every-step estimate,
the held mean within its derived bound) is tested in the core (crates/uam-core/tests/hold.rs)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import uamgpr
from uamgpr.learn.controllers import GP_PREDICTION_INTERVAL, GP_VARIANCE_INTERVAL, controller_flight
from uamgpr.study.reproduce import case_models


@pytest.fixture(scope="module")
def trained() -> tuple[uamgpr.Scenario, object, object]:
    sc = uamgpr.scenarios.get("case2_plus30").with_(duration=2.0)
    _, models, structured = case_models(sc, seed=0, n_restarts=1)
    return sc, models, structured


def _changes(a: np.ndarray) -> np.ndarray:
    """Indices k at which row k differs from row k − 1."""
    return np.flatnonzero(np.any(a[1:] != a[:-1], axis=1)) + 1


@pytest.mark.parametrize("name", ["gpr", "hybrid", "hybrid_indi"])
def test_the_default_flight_predicts_at_its_intervals(name: str, trained: tuple) -> None:
    sc, models, structured = trained
    fly, est = controller_flight(name, sc, models, structure_models=structured)
    flight = uamgpr.simulate(fly, est)
    variance = _changes(flight.estimate_variance)
    assert len(variance) > 0
    assert np.all(variance % GP_VARIANCE_INTERVAL == 0)
    if name == "gpr":
        # The paper's estimate is the GP mean alone: it too moves only at prediction steps.
        mean = _changes(flight.estimate)
        assert len(mean) > 0 and np.all(mean % GP_PREDICTION_INTERVAL == 0)
    # Told to predict every step, it is the every-step flight again (a variance changing
    # between the old prediction steps shows it).
    fly, every = controller_flight(name, sc, models, structure_models=structured, prediction_interval=1,
                                   variance_interval=1)  # fmt: skip
    assert np.any(_changes(uamgpr.simulate(fly, every).estimate_variance) % GP_VARIANCE_INTERVAL != 0)


def test_online_predicts_every_step_by_default(trained: tuple) -> None:
    sc, models, structured = trained
    fly, est = controller_flight("online", sc, models)
    assert np.any(_changes(uamgpr.simulate(fly, est).estimate_variance) % GP_PREDICTION_INTERVAL != 0)


def _builders(trained: tuple) -> dict[str, object]:
    sc, models, structured = trained
    cores = [m.to_core() for m in models]
    structure = [m.to_core() for m in structured]
    feats = list(uamgpr.learn.features.DEFAULT_FEATURES)
    sfeats = list(uamgpr.learn.features.STRUCTURE_FEATURES)
    v = sc.vehicle
    return {
        "gpr": lambda **kw: uamgpr.Estimator.gpr(cores, feats, **kw),
        "hybrid": lambda **kw: uamgpr.Estimator.hybrid(structure, sfeats, v, **kw),
        "hybrid_indi": lambda **kw: uamgpr.Estimator.hybrid_indi(structure, sfeats, v, 1e-3, **kw),
        "online": lambda **kw: uamgpr.Estimator.online(cores, feats, v, **kw),
    }


@pytest.mark.parametrize("field", ["prediction_interval", "variance_interval"])
@pytest.mark.parametrize("bad", [0, -3, 1.5, True, "10", float("nan")])
def test_a_bad_interval_is_refused_by_name(field: str, bad: object, trained: tuple) -> None:
    for build in _builders(trained).values():
        with pytest.raises(uamgpr.ParameterError) as info:
            build(**{field: bad})  # type: ignore[operator]
        assert info.value.field == field


def test_a_held_estimator_pickles_with_its_intervals(trained: tuple) -> None:
    for build in _builders(trained).values():
        held = build(prediction_interval=10, variance_interval=100)  # type: ignore[operator]
        again = pickle.loads(pickle.dumps(held))
        assert again == held
        assert held != build(prediction_interval=10, variance_interval=50)  # type: ignore[operator]
        assert build() == build(prediction_interval=1, variance_interval=1)  # type: ignore[operator]
