"""Flights bit for bit across a refactoring (issue 17: the house was rebuilt, the arithmetic
was not to change).

The digests in ``tests/data/flight_digests.json`` were recorded on the tree *before* the
modules moved (commit fca8598), by ``python tests/test_bit_identity.py --record``. They
cover every named scenario and ``disturbance_change`` flown with every controller of the
study (the models trained on the scenario's disturbance, as ``run_case`` does, at seeds 0
and 7), the trained models themselves, case 1's ``gpr`` flight with the compensator in
f32, and case 1's measured steps replayed through ``Autopilot.step``, the Python side the
C golden vectors are compared with bit for bit (``tests/test_ffi_golden.py``).

Re-recorded once since, on purpose (issue 18): ``nominal`` became the disturbance-free
flight (``Scenario.disturbance_free``), so the 14 ``nominal`` digests of the scenarios with
wind, gusts, turbulence, a CG offset, a payload change, a fault or sensors changed; the other
196 were compared before recording and were unchanged, bit for bit. Then the online
learner's feed-forward was bounded by the range of its targets (issue 18): 11 of the 26
``online`` digests changed (turbulence at seed 0 no longer loses the vehicle), nothing else.
The 16 digests of ``wind_steps_repeated`` were added with that scenario; none changed.

Issue 19 made ``gpr``, ``hybrid`` and ``hybrid_indi`` hold the GP's prediction between
prediction steps (``GP_PREDICTION_INTERVAL``, ``GP_VARIANCE_INTERVAL``). The recorded
digests are still flown with a prediction every step (both intervals 1: the core's
default, the C ABI's), and none changed; the held flights of ``gpr`` and ``hybrid`` have
digests of their own (``…/gpr@held``, ``…/hybrid@held``), added then.

Re-recorded on purpose once more (issue 18, on top of 8988f06): the structure-aware GP
is trained on an identification flight in the scenario's steady conditions
(``uamgpr.learn.training.identification_scenario``). The 20 ``hybrid`` and
``hybrid@held`` digests of the five scenarios that have such conditions (``cg_offset``,
``gust`` and ``wind_steps_repeated`` with their rotor aerodynamics, ``turbulence``, and
``rotor_failure`` with its rotor failed from the start) changed; the other 262, case 1
and case 2 among them, were compared before recording and were unchanged, bit for bit.

A digest is a SHA-256 over the raw IEEE-754 bytes of every recorded array, so a change in
the last bit of any sample, a signed zero or a NaN changes it. Record again only when the
arithmetic is meant to change, and say so in the commit.
"""

from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

DIGESTS = Path(__file__).resolve().parent / "data" / "flight_digests.json"
#: The study's controllers when the digests were recorded (a fixed list: the registry may
#: grow, these flights must not change).
CONTROLLERS = ("nominal", "baseline", "observer", "observer_fast", "gpr", "hybrid", "online")
SEEDS = (0, 7)
FIELDS = (
    "t", "euler", "rates", "velocity", "position", "command", "rate_command", "moment_command", "throttle",
    "unallocated", "disturbance", "estimate", "estimate_variance", "wind", "measured_euler", "measured_rates",
)  # fmt: skip


def digest(arrays: list[np.ndarray]) -> str:
    """SHA-256 over the arrays' shapes and little-endian float64 bytes, in order."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a, dtype="<f8")
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def flight_digest(result: Any) -> str:
    return digest([getattr(result, name) for name in FIELDS])


def model_digest(models: Any) -> str:
    """The trained models: hyperparameters, inputs, targets and weights as the core holds them."""
    from uamgpr.export import core_parts

    arrays: list[np.ndarray] = []
    for m in models:
        parts = core_parts(m)
        arrays += [np.asarray(v, dtype=float).ravel() for _, v in sorted(parts.items()) if not isinstance(v, str)]
    return digest(arrays)


def scenario_names() -> list[str]:
    import uamgpr

    return [*uamgpr.scenarios.names(), "disturbance_change"]


#: The controllers whose default flight holds the GP's prediction.
HELD = ("gpr", "hybrid")


@contextmanager
def every_step() -> Iterator[None]:
    """The controllers predicting every control step, as when the digests were recorded."""
    from uamgpr.learn import controllers

    saved = controllers.GP_PREDICTION_INTERVAL, controllers.GP_VARIANCE_INTERVAL
    controllers.GP_PREDICTION_INTERVAL, controllers.GP_VARIANCE_INTERVAL = 1, 1
    try:
        yield
    finally:
        controllers.GP_PREDICTION_INTERVAL, controllers.GP_VARIANCE_INTERVAL = saved


def case_digests(name: str, seed: int) -> dict[str, str]:
    from uamgpr.reproduce import run_case

    with every_step():
        out = _every_step_digests(name, seed)
    held = run_case(name, seed=seed, controllers=("nominal", *HELD))
    out.update({f"{name}/{seed}/{c}@held": flight_digest(held.flights[c]) for c in HELD})
    return out


def _every_step_digests(name: str, seed: int) -> dict[str, str]:
    from uamgpr.reproduce import run_case

    from uamgpr.errors import SingularityError

    try:
        case = run_case(name, seed=seed, controllers=CONTROLLERS)
    except SingularityError:
        # A controller that loses the vehicle (``online`` did in turbulence before its
        # bound, issue 18): fly the others, and record where and how it was lost (the
        # message carries the time to 0.1 ms).
        flyable = tuple(c for c in CONTROLLERS if c != "online")
        case = run_case(name, seed=seed, controllers=flyable)
        with pytest.raises(SingularityError) as lost:
            run_case(name, seed=seed, controllers=("nominal", "online"))
        out = {f"{name}/{seed}/online": "lost: " + str(lost.value)}
    else:
        out = {}
    out.update({f"{name}/{seed}/{c}": flight_digest(f) for c, f in case.flights.items()})
    out[f"{name}/{seed}/models"] = model_digest(case.models)
    return out


def replay_digest() -> dict[str, str]:
    """Case 1's f32 ``gpr`` flight, and its measured steps replayed through
    ``Autopilot.step`` (the reference of the C golden vectors)."""
    from uamgpr import _core, scenarios
    from uamgpr.data import DEFAULT_FEATURES
    from uamgpr.reproduce import run_case
    from uamgpr.simulation import simulate

    with every_step():
        case = run_case("case1", seed=0, controllers=("nominal", "gpr"))
    scenario = case.scenario
    cores = [m.to_core("float32") for m in case.models]
    f32 = simulate(scenario, _core.Estimator.gpr(cores, list(DEFAULT_FEATURES), dtype="float32"))
    flight = case.flights["gpr"]
    estimator = _core.Estimator.gpr([m.to_core() for m in case.models], list(DEFAULT_FEATURES), with_variance=True)
    autopilot = scenarios.get("case1").autopilot()
    dt = 1.0 / scenario.rate_hz
    rows = np.empty((len(flight.t), 21))
    for k in range(len(flight.t)):
        out = autopilot.step(
            flight.measured_euler[k], flight.measured_rates[k], flight.velocity[k], flight.command[k],
            estimator=estimator, dt=dt, time=flight.t[k],
        )  # fmt: skip
        rows[k] = [
            *out.throttle, *out.estimate, *out.estimate_variance, *out.rate_command, *out.moment_command,
            out.thrust_command,
        ]  # fmt: skip
    return {"case1/0/gpr_float32": flight_digest(f32), "case1/0/autopilot_step_replay": digest([rows])}


def all_digests() -> dict[str, str]:
    out: dict[str, str] = {}
    for seed in SEEDS:
        for name in scenario_names():
            out.update(case_digests(name, seed))
    out.update(replay_digest())
    return out


@pytest.fixture(scope="module")
def recorded() -> dict[str, str]:
    return dict(json.loads(DIGESTS.read_text())["digests"])


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", scenario_names())
def test_every_controller_flies_the_scenario_bit_for_bit(name: str, seed: int, recorded: dict[str, str]) -> None:
    got = case_digests(name, seed)
    changed = sorted(k for k, v in got.items() if recorded.get(k) != v)
    assert not changed, f"flights or models no longer bit-identical to the recorded tree: {changed}"


def test_f32_flight_and_the_golden_replay_are_bit_for_bit(recorded: dict[str, str]) -> None:
    got = replay_digest()
    changed = sorted(k for k, v in got.items() if recorded.get(k) != v)
    assert not changed, f"no longer bit-identical to the recorded tree: {changed}"


def test_the_record_covers_every_flight(recorded: dict[str, str]) -> None:
    # Every scenario × seed × controller (+ models) and the two replays; nothing missing.
    expected = len(SEEDS) * len(scenario_names()) * (len(CONTROLLERS) + 1 + len(HELD)) + 2
    assert len(recorded) == expected
    # The digest sees the data: models trained at another seed, and the flights they fly,
    # digest differently (a digest that ignored the numbers would not).
    for name in scenario_names():
        assert recorded[f"{name}/0/models"] != recorded[f"{name}/7/models"]
    assert recorded["case1/0/gpr"] != recorded["case1/7/gpr"]
    assert recorded["case1/0/gpr"] != recorded["case1/0/gpr_float32"]
    # Holding the prediction changes the flight (the digest sees that too).
    assert recorded["case1/0/gpr"] != recorded["case1/0/gpr@held"]


if __name__ == "__main__" and sys.argv[1:] == ["--record"]:
    import subprocess

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    payload = {"recorded_at": commit, "digests": all_digests()}
    tmp = DIGESTS.with_suffix(".tmp")
    tmp.write_text(json.dumps(payload, indent=1, sort_keys=True) + "\n")
    tmp.replace(DIGESTS)
    print(f"recorded {len(payload['digests'])} digests at {commit} into {DIGESTS}")
