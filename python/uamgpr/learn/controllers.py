"""The controllers: one registry of what each is, and what each flies.

:data:`REGISTRY` names every controller with what it needs and where it can fly;
:mod:`uamgpr.study.reproduce`, :mod:`uamgpr.campaign` and the command line (``--controller``
choices and help) read their lists from it, so they agree:

* ``nominal``: the disturbance-free flight (:meth:`Scenario.disturbance_free`: the
  model's own vehicle with no disturbance, model error, wind, gusts, turbulence, CG offset,
  payload change or fault, perfect sensors), no compensation (the reference response);
* ``baseline``: the disturbance, no compensation;
* ``observer``: Chen's nonlinear disturbance observer, L = 10/s (:data:`OBSERVER_GAIN`);
* ``observer_fast``: the same observer well tuned, L = 30/s (:data:`OBSERVER_FAST_GAIN`);
* ``indi``: incremental nonlinear dynamic inversion in its estimate form
  (``_core.Estimator.indi``): the measured angular acceleration the model does not explain,
  the allocated moment through the model's rotor lag, low-passed by a second-order
  Butterworth at :data:`INDI_CUTOFF_HZ` (the same filter on both, as INDI synchronises them);
* ``gpr``: the paper's, one GP per axis on eq. 38's inputs trained offline on quasi-steady
  data, posterior mean as the estimate, latent variance alongside;
* ``hybrid``: GP + observer (``_core.Estimator.hybrid``): a GP on the structure-aware
  inputs (:data:`uamgpr.learn.features.STRUCTURE_FEATURES`, with the acting moment), trained offline
  on data drawn from the whole of an identification flight in the scenario's steady
  conditions (:func:`uamgpr.learn.training.identification_scenario`), transients included,
  as variance-weighted feed-forward, and the L = 30/s observer on the residual;
* ``hybrid_indi``: the hybrid's structure-aware GP with INDI (``indi``) in place of the
  observer on the residual (``_core.Estimator.hybrid_indi``);
* ``online``: GP + observer learning in flight (``_core.Estimator.online``), on eq. 38's
  inputs, warm-started from the paper's offline models (a moment feature learnt in closed
  loop would teach the GP its own estimate: M ≈ −I d̂ there);
* ``truth``: the plant's true lumped disturbance each control step, as the autopilot's
  model sees it (``_core.Estimator.truth``, simulation only): no estimator can know more
  of the disturbance acting now, so its figures are the floor of every other's.

:func:`controller_flight` builds what a controller flies for a scenario (the scenario
and the core estimator).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from .. import _core
from ..errors import ParameterError
from ..sim.scenario import Scenario
from .features import DEFAULT_FEATURES, STRUCTURE_FEATURES
from .gp import GaussianProcess

__all__ = [
    "CAMPAIGN_CONTROLLERS",
    "CONTROLLERS",
    "CORE_CAPACITY",
    "ESTIMATING",
    "GP_PREDICTION_INTERVAL",
    "GP_VARIANCE_INTERVAL",
    "INDI_CUTOFF_HZ",
    "MODEL_CONTROLLERS",
    "OBSERVER_FAST_GAIN",
    "OBSERVER_GAIN",
    "ONLINE_ERROR_THRESHOLD",
    "ONLINE_MAX_RATE",
    "ONLINE_MIN_INTERVAL",
    "ONLINE_WINDOW",
    "REGISTRY",
    "SIMULATE_CONTROLLERS",
    "STRUCTURE_CONTROLLERS",
    "Controller",
    "controller_colour",
    "controller_flight",
    "describe",
    "gpr_estimator",
]


@dataclass(frozen=True)
class Controller:
    """One controller: ``name``; ``description`` (one line, for help texts);
    ``needs_models``: flies trained GP models (:func:`controller_flight` needs them);
    ``estimates``: has a disturbance estimate (its estimate metrics are computed);
    ``structure``: flies the structure-aware models (``structure_models``);
    ``campaigns``: a Monte Carlo campaign can fly it; ``simulate``: ``uamgpr simulate
    --controller`` can fly it; ``colour``: its colour in every figure the project draws
    (matplotlib's and bokeh's, hex)."""

    name: str
    description: str
    colour: str
    needs_models: bool = False
    estimates: bool = False
    structure: bool = False
    campaigns: bool = True
    simulate: bool = False


#: Every controller, in the order tables and figures list them.
REGISTRY: dict[str, Controller] = {
    c.name: c
    for c in (
        Controller("nominal", "the disturbance-free flight: the model's own vehicle, nothing disturbing it, perfect "
                   "sensors, no compensation (the reference response)", colour="#b8b8b8"),  # fmt: skip
        Controller("baseline", "the disturbance, no compensation", simulate=True, colour="#d62728"),
        Controller("observer", "Chen's nonlinear disturbance observer, L = 10/s", estimates=True, simulate=True,
                   colour="#2ca02c"),  # fmt: skip
        Controller("observer_fast", "the same observer well tuned, L = 30/s", estimates=True, colour="#bcbd22"),
        Controller("indi", f"INDI: the measured angular acceleration the model does not explain, through a "
                   f"{_core.DEFAULT_INDI_CUTOFF_HZ:g} Hz Butterworth, the rotor lag modelled",
                   estimates=True, simulate=True, colour="#17becf"),  # fmt: skip
        Controller("gpr", "the paper's GPR: one GP per axis on eq. 38's inputs, trained offline",
                   needs_models=True, estimates=True, simulate=True, colour="#1f77b4"),  # fmt: skip
        Controller("hybrid", "GP on structure-aware inputs + the L = 30/s observer on the residual",
                   needs_models=True, estimates=True, structure=True, colour="#9467bd"),  # fmt: skip
        Controller("hybrid_indi", "the hybrid's structure-aware GP with INDI on the residual",
                   needs_models=True, estimates=True, structure=True, colour="#8c564b"),  # fmt: skip
        Controller("online", "GP + observer learning in flight, warm-started from the GPR's models",
                   needs_models=True, estimates=True, colour="#ff7f0e"),  # fmt: skip
        Controller("truth", "the plant's true lumped disturbance each step as d̂: the floor of every estimator",
                   estimates=True, simulate=True, colour="#7f7f7f"),  # fmt: skip
    )
}
#: All controllers.
CONTROLLERS = tuple(REGISTRY)


def controller_colour(name: str) -> str:
    """The colour of controller ``name`` in every figure (:attr:`Controller.colour`); a
    study's tuned variant (``observer_tuned``, ``indi_tuned``) has its controller's colour
    (its figures mark it apart by the marker); any other name black."""
    base = name.removesuffix("_tuned")
    return REGISTRY[base].colour if base in REGISTRY else "#000000"

#: Controllers that fly trained GP models (:func:`controller_flight` needs ``models``;
#: ``hybrid`` also its structure-aware ``structure_models``).
MODEL_CONTROLLERS = tuple(c for c in CONTROLLERS if REGISTRY[c].needs_models)
#: Controllers that fly the structure-aware models (``structure_models``).
STRUCTURE_CONTROLLERS = tuple(c for c in CONTROLLERS if REGISTRY[c].structure)
#: The controllers a Monte Carlo campaign can fly.
CAMPAIGN_CONTROLLERS = tuple(c for c in CONTROLLERS if REGISTRY[c].campaigns)
#: Controllers that estimate the disturbance.
ESTIMATING = tuple(c for c in CONTROLLERS if REGISTRY[c].estimates)
#: Controllers ``uamgpr simulate --controller`` flies.
SIMULATE_CONTROLLERS = tuple(c for c in CONTROLLERS if REGISTRY[c].simulate)
#: Most training points per axis a core GP built from Python holds.
CORE_CAPACITY: int = _core.CORE_GP_CAPACITY
# The estimators' defaults are the core's (``uam_core::estimation``), read here once.
#: Chen's observer gain L (1/s) of ``observer``: a 0.1 s time constant.
OBSERVER_GAIN: float = _core.DEFAULT_OBSERVER_GAIN
#: The well-tuned observer of ``observer_fast`` and of the hybrid's residual (1/s).
OBSERVER_FAST_GAIN: float = _core.DEFAULT_HYBRID_OBSERVER_GAIN
#: The cutoff (Hz) of ``indi``'s Butterworth filter.
INDI_CUTOFF_HZ: float = _core.DEFAULT_INDI_CUTOFF_HZ
#: The online estimator's learning window (points per axis), insertion threshold
#: (rad/s²), shortest interval between insertions (s) and the largest body rate at which
#: an axis learns (rad/s, 0.11 deg/s: steady flight only; at 0.05 rad/s learning caught
#: the saturated transients of case 2, whose moment-driven estimates eq. 38's inputs
#: cannot explain, and the yaw estimate diverged, at 0.01 rad/s it still rang;
#: docs/learning.md).
ONLINE_WINDOW: int = _core.DEFAULT_ONLINE_WINDOW
ONLINE_ERROR_THRESHOLD: float = _core.DEFAULT_ONLINE_ERROR_THRESHOLD
ONLINE_MIN_INTERVAL: float = _core.DEFAULT_ONLINE_MIN_INTERVAL
ONLINE_MAX_RATE: float = _core.DEFAULT_ONLINE_MAX_RATE
#: Control steps between two GP predictions of ``gpr``, ``hybrid`` and ``hybrid_indi``
#: (100 Hz at 1 kHz), and fewest between two of its variance (10 Hz), held in between:
#: over the named scenarios at seeds 0-1 (sensors on) no tilt RMSE moved by 1 % or more
#: against a prediction every step, and the flights cost 1.3-2.0× the uncompensated one
#: instead of 6.5-20× (``benches/prediction_interval.py``, docs/benchmarks.md). ``online``
#: predicts every step: its event-triggered insertions make its flights sensitive to any
#: change of the estimate (a variance held over 10 steps moved one flight by 23 %).
GP_PREDICTION_INTERVAL: int = 10
GP_VARIANCE_INTERVAL: int = 100


def describe(names: Sequence[str]) -> str:
    """``name (description)`` of each controller of ``names``, for help texts."""
    return "; ".join(f"{n} ({REGISTRY[n].description})" for n in names)


def gpr_estimator(
    models: Sequence[GaussianProcess], features: Sequence[str], *, with_variance: bool = True,
    actuator_time_constant: float = 0.0, dtype: Literal["float64", "float32"] = "float64",
    prediction_interval: int | None = None, variance_interval: int | None = None,
) -> _core.Estimator:  # fmt: skip
    """The allocation-free core estimator built from three fitted GPs (p, q, r), in
    ``dtype`` (``float32``: the models rounded to f32 and the compensator run in f32
    inside the f64 loop, as a single-precision flight computer would)."""
    return _core.Estimator.gpr(
        [m.to_core(dtype) for m in models], list(features), with_variance=with_variance,
        actuator_time_constant=actuator_time_constant, dtype=dtype, prediction_interval=prediction_interval,
        variance_interval=variance_interval,
    )  # fmt: skip


def controller_flight(
    name: str, scenario: Scenario, models: Sequence[GaussianProcess] | None = None, *,
    features: Sequence[str] = DEFAULT_FEATURES, observer_gain: Sequence[float] | None = None,
    with_variance: bool = True, structure_models: Sequence[GaussianProcess] | None = None,
    prediction_interval: int | None = None, variance_interval: int | None = None,
    error_threshold: float = ONLINE_ERROR_THRESHOLD, max_age: float = math.inf,
) -> tuple[Scenario, _core.Estimator | None]:  # fmt: skip
    """What controller ``name`` (one of :data:`CONTROLLERS`) flies for ``scenario``: the
    scenario (``nominal`` flies its :meth:`Scenario.disturbance_free` version) and the
    estimator (None: no compensation). ``gpr`` and ``online`` need ``models`` (on
    ``features``), ``hybrid`` needs ``structure_models`` (on
    :data:`uamgpr.learn.features.STRUCTURE_FEATURES`). ``observer_gain`` replaces ``observer``'s
    L = 10/s. ``gpr``, ``hybrid`` and ``hybrid_indi`` predict every
    ``prediction_interval``-th control step (default :data:`GP_PREDICTION_INTERVAL`), the
    variance every ``variance_interval``-th (default :data:`GP_VARIANCE_INTERVAL`), held in
    between; ``online`` every step unless told, and inserts where its estimate and its GP
    differ by more than ``error_threshold`` (rad/s², :data:`ONLINE_ERROR_THRESHOLD`) and
    forgets what it learnt once older than ``max_age`` (s; the default, ``math.inf``: never)."""
    if name not in CONTROLLERS:
        raise ParameterError("controller", f"must be one of {', '.join(CONTROLLERS)}, got {name!r}")
    held = GP_PREDICTION_INTERVAL if prediction_interval is None else prediction_interval
    held_variance = GP_VARIANCE_INTERVAL if variance_interval is None else variance_interval
    vehicle = scenario.vehicle
    fast = (OBSERVER_FAST_GAIN,) * 3
    if name == "nominal":
        return scenario.disturbance_free(), None
    if name == "baseline":
        return scenario, None
    if name == "observer":
        return scenario, _core.Estimator.observer(vehicle, observer_gain or (OBSERVER_GAIN,) * 3)
    if name == "observer_fast":
        return scenario, _core.Estimator.observer(vehicle, fast)
    if name == "indi":
        return scenario, _core.Estimator.indi(vehicle, 1.0 / scenario.rate_hz, INDI_CUTOFF_HZ)
    if name == "truth":
        return scenario, _core.Estimator.truth()
    if name == "hybrid":
        if structure_models is None:
            raise ParameterError("controller", "'hybrid' needs structure-aware models (structure_models)")
        cores = [m.to_core() for m in structure_models]
        return scenario, _core.Estimator.hybrid(
            cores, list(STRUCTURE_FEATURES), vehicle, fast, prediction_interval=held, variance_interval=held_variance
        )
    if name == "hybrid_indi":
        if structure_models is None:
            raise ParameterError("controller", "'hybrid_indi' needs structure-aware models (structure_models)")
        cores = [m.to_core() for m in structure_models]
        return scenario, _core.Estimator.hybrid_indi(
            cores, list(STRUCTURE_FEATURES), vehicle, 1.0 / scenario.rate_hz, INDI_CUTOFF_HZ,
            prediction_interval=held, variance_interval=held_variance,
        )  # fmt: skip
    if models is None:
        raise ParameterError("controller", f"{name!r} needs trained models")
    if name == "online":
        # On eq. 38's inputs, warm-started from the paper's models: in closed loop the
        # acting moment compensates the disturbance (M ≈ −I d̂), so points learnt in flight
        # on a moment feature would teach the GP d̂ as a function of itself, a positive
        # feedback that diverges.
        return scenario, _core.Estimator.online(
            [m.to_core() for m in models], list(features), vehicle, fast,
            window=ONLINE_WINDOW, error_threshold=error_threshold, min_interval=ONLINE_MIN_INTERVAL,
            max_rate=ONLINE_MAX_RATE, max_age=max_age, prediction_interval=prediction_interval,
            variance_interval=variance_interval,
        )  # fmt: skip
    return scenario, gpr_estimator(
        models, features, with_variance=with_variance, prediction_interval=held, variance_interval=held_variance
    )
