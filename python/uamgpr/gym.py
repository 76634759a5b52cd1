"""A Gymnasium environment of the octa-rotor's attitude: :class:`AttitudeEnv`.

The flight is ``uamgpr.simulate``'s (the same plant, sensors, disturbance models,
events and estimator, in the core), flown one control step per :meth:`AttitudeEnv.step`
with the agent's action in place of one of the autopilot's loops (``level``):

* ``"rates"``: the body-rate command (p_c, q_c, r_c), rad/s, in place of the outer loop;
  our inner loop (with the estimator's disturbance estimate), tilt-compensated collective
  and allocation fly it;
* ``"moments"``: the moment command (L, M, N), N·m, in place of both loops; our collective
  and allocation fly it (no estimate is added);
* ``"throttles"``: the eight rotor throttles in [0, 1] (rotors 1..8), in place of the
  whole autopilot.

The conventions are RotorPy's and gym-pybullet-drones': ``reset(seed)`` returns
``(observation, info)`` and ``step(action)`` returns
``(observation, reward, terminated, truncated, info)``.

Observation (float64): the measured Euler angles φ θ ψ (rad), body rates p q r (rad/s)
and body velocity u v w (m/s), and the attitude command φ_c θ_c ψ_c (rad) in force, what
the flight computer knows at the start of the step; with an estimator, then the
disturbance estimate d̂ (rad/s²) of the previous step (zero at reset).

Reward: ``-(e_φ² + e_θ² + e_ψ²)`` per step, e the attitude error after the step (the
command in force minus the true attitude, rad, the yaw error wrapped to (−π, π]: the
outer loop's error). ``terminated`` on a loss of
control: |φ| or |θ| beyond :data:`uamgpr.EULER_LIMIT_DEG` (the Euler-angle autopilot's
limit), or the plant diverging; that step's reward is then ``-loss_cost(scenario)`` per
step left in the episode, the largest cost any step within the limit can have, so that
crashing never pays. ``truncated`` at the scenario's duration.

``info``: ``time`` (s) of the step's start; with ``info_sample=True``, ``sample``, the
step's sample as one row laid out as :data:`LAYOUT` (:meth:`AttitudeEnv.sample_fields`
names its ``throttle``, ``rate_command``, ``moment_command``, ``estimate``, true
``disturbance``, …: the flight's whole record, at about 0.1 µs a step); on a loss of
control, ``lost`` says why.

Seeds: with ``resample_seeds=False`` (the default) every episode flies the scenario's own
turbulence and sensor seeds, so an episode is the scenario's flight; with ``True``, each
reset draws new ones from the environment's generator (``reset(seed=...)`` makes the
sequence reproducible).

The environment is registered with Gymnasium as ``"uamgpr/Attitude-v0"``
(``gymnasium.make("uamgpr/Attitude-v0", scenario=...)``, ``gymnasium.make_vec``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Literal, SupportsFloat, cast

import numpy as np
import numpy.typing as npt

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("uamgpr.gym needs gymnasium: pip install 'uamgpr[gym]'") from exc

from . import _core
from .errors import ParameterError
from .sim.flight import flight_arguments
from .sim.scenario import Scenario
from .validation import check_type, noise_seed

__all__ = ["AttitudeEnv", "ENV_ID", "LAYOUT", "LEVELS", "loss_cost"]

FloatArray = npt.NDArray[np.float64]

#: The control levels an agent can act at.
LEVELS = ("rates", "moments", "throttles")
#: The layout of a sample row (``info["sample"]``): name → (start, width).
LAYOUT: dict[str, tuple[int, int]] = dict(_core.FlightStepper.layout())
#: The Gymnasium id this module registers.
ENV_ID = "uamgpr/Attitude-v0"

#: The largest rate command of the action space (rad/s): 2 rad/s, well beyond the
#: paper's attitude steps (30° in τ_φ = 0.5 s is about 1 rad/s).
MAX_RATE = 2.0


def loss_cost(scenario: Scenario) -> float:
    """The reward lost per step left in the episode when control is lost: the largest
    cost a step within the Euler-angle limit can have in ``scenario``, so that a crash
    never pays better than flying on, however badly. Roll and pitch at the limit on the
    far side of the largest command, (|φ_c| + 85°)² + (|θ_c| + 85°)², and the yaw half a
    turn off, π² (rad²)."""
    limit = math.radians(_core.EULER_LIMIT_DEG)
    roll = max((abs(s.roll) for s in scenario.steps), default=0.0) + limit
    pitch = max((abs(s.pitch) for s in scenario.steps), default=0.0) + limit
    return roll**2 + pitch**2 + math.pi**2


class AttitudeEnv(gymnasium.Env[FloatArray, FloatArray]):
    """The attitude of ``scenario``'s octa-rotor, controlled at ``level`` (see the module
    docs), with ``estimator`` (a :class:`uamgpr.Estimator`, its fresh copy each episode)
    compensating the disturbance in our inner loop and observed by the agent.

    Action space: ``"rates"`` a box of ±:data:`MAX_RATE` rad/s; ``"moments"`` the box of
    moments the rotors can give at all (each axis from the sum of the negative to the sum of
    the positive entries of the allocator's effectiveness Ψ, N·m); ``"throttles"`` [0, 1]⁸.
    An action outside it, of the wrong shape or not finite is refused
    (:class:`uamgpr.ParameterError` naming ``action``, by the core); wrap the environment in
    ``gymnasium.wrappers.ClipAction`` to clip instead."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scenario: Scenario,
        level: str = "rates",
        estimator: _core.Estimator | None = None,
        *,
        resample_seeds: bool = False,
        info_sample: bool = False,
    ) -> None:
        check_type("scenario", scenario, Scenario)
        if level not in LEVELS:
            raise ParameterError("level", f"must be one of {', '.join(LEVELS)}, got {level!r}")
        if estimator is not None:
            check_type("estimator", estimator, _core.Estimator)
        self.scenario = scenario
        self.level = cast(Literal["rates", "moments", "throttles"], level)
        self.estimator = estimator
        self.resample_seeds = bool(resample_seeds)
        self.info_sample = bool(info_sample)
        flight_arguments(scenario, estimator)  # the scenario's checks, now rather than at reset
        # Gymnasium types a Box as Space[NDArray[floating | integer]], not its dtype's.
        self.action_space: spaces.Box  # type: ignore[assignment]
        if level == "rates":
            self.action_space = spaces.Box(-MAX_RATE, MAX_RATE, shape=(3,), dtype=np.float64)
        elif level == "moments":
            psi = _core.Allocator(
                scenario.plant, method=scenario.allocation, failed_rotors=list(scenario.failed_rotors)
            ).effectiveness[1:]
            low = np.where(psi < 0.0, psi, 0.0).sum(axis=1)
            high = np.where(psi > 0.0, psi, 0.0).sum(axis=1)
            self.action_space = spaces.Box(low, high, dtype=np.float64)
        else:
            self.action_space = spaces.Box(0.0, 1.0, shape=(_core.NUM_ROTORS,), dtype=np.float64)
        size = 12 + (3 if estimator is not None else 0)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[FloatArray, dict[str, Any]]:
        """A new episode: the scenario's flight from the hover trim (new turbulence and
        sensor seeds with ``resample_seeds``); ``(observation, {"time": 0.0})``.
        ``seed``: None or a whole number 0 … 2⁶³ − 1 (a numpy integer too), as every noise
        seed of the package (:data:`uamgpr.validation.NOISE_SEED_MAX`)."""
        super().reset(seed=None if seed is None else noise_seed("seed", seed))
        scenario = self.scenario
        if self.resample_seeds:
            seeds = [int(s) for s in self.np_random.integers(0, 2**63 - 1, size=2)]
            if scenario.turbulence is not None:
                scenario = scenario.with_(turbulence=dataclasses.replace(scenario.turbulence, seed=seeds[0]))
            if scenario.sensors is not None:
                scenario = scenario.with_(sensors=dataclasses.replace(scenario.sensors, seed=seeds[1]))
        flight = _core.FlightStepper(
            **flight_arguments(scenario, self.estimator),
            level=self.level,
            action_low=self.action_space.low,
            action_high=self.action_space.high,
            observe_estimate=self.estimator is not None,
            loss_cost=loss_cost(scenario),
            info_sample=self.info_sample,
        )
        self.step = flight.transition  # type: ignore[method-assign]
        return flight.observation(), {"time": 0.0}

    def step(self, action: Any) -> tuple[FloatArray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Fly one control step with ``action`` at the environment's level. Between
        :meth:`reset` and the end of the episode this method is the native stepper's
        transition itself (``_core.FlightStepper.transition``: the action's checks, the
        step, the reward, the ends of the episode, ``info``), bound to the instance, so
        that a step costs one call into the core; before a reset it refuses."""
        raise ParameterError("step", "comes before reset(): call reset() to start an episode")

    @staticmethod
    def sample_fields(row: FloatArray) -> dict[str, FloatArray]:
        """The named fields of a sample row (``info["sample"]``): ``throttle``,
        ``rate_command``, ``moment_command``, ``estimate``, ``disturbance``, … as
        :class:`uamgpr.SimulationResult` names them (views of the row)."""
        return {name: row[start : start + width] for name, (start, width) in LAYOUT.items()}


def _make(**kwargs: Any) -> AttitudeEnv:
    return AttitudeEnv(**kwargs)


gymnasium.register(id=ENV_ID, entry_point=_make, disable_env_checker=True)
