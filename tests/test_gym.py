"""The Gymnasium environment (uamgpr.gym.AttitudeEnv): Gymnasium's own checker, same-seed
rollouts bit for bit, our outer loop as the policy at the rate level flying
uamgpr.simulate's flight bit for bit, the throttle level's hover trim, a vectorised env,
losses of control, and bad actions refused by name."""

from __future__ import annotations

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the [gym] extra (gymnasium) is not installed")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import uamgpr  # noqa: E402
from uamgpr import Estimator, ParameterError, simulate  # noqa: E402
from uamgpr.gym import ENV_ID, LAYOUT, LEVELS, AttitudeEnv, loss_cost  # noqa: E402
from uamgpr.sim import scenarios  # noqa: E402


def short(name: str, duration: float = 2.0) -> uamgpr.Scenario:
    return scenarios.get(name).with_(duration=duration)


def policy_rollout(env: AttitudeEnv, seed: int) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """Our outer loop (the autopilot's rate command from the observation) as the policy."""
    autopilot = env.scenario.autopilot()
    obs, _ = env.reset(seed=seed)
    observations, rows, rewards = [obs], [], []
    while True:
        out = autopilot.step(obs[0:3], obs[3:6], obs[6:9], obs[9:12])
        obs, reward, terminated, truncated, info = env.step(out.rate_command)
        observations.append(obs)
        rows.append(info["sample"])
        rewards.append(float(reward))
        if terminated or truncated:
            return np.array(observations), np.array(rows), rewards


@pytest.mark.parametrize("level", LEVELS)
def test_gymnasium_checker_passes(level: str) -> None:
    env = AttitudeEnv(short("case1", 0.5), level, Estimator.observer(uamgpr.VehicleParams()))
    check_env(env, skip_render_check=True)


def test_rate_level_with_our_outer_loop_is_simulate() -> None:
    """Turbulence, noisy sensors and an observer: the environment's flight, with our own
    outer loop choosing the rate command from the observation, is uamgpr.simulate's
    flight bit for bit, and each observation is what the flight computer measured."""
    scenario = short("turbulence", 3.0).with_(sensors=uamgpr.Sensors(seed=7))
    estimator = Estimator.observer(scenario.vehicle)
    reference = simulate(scenario, estimator)
    env = AttitudeEnv(scenario, "rates", estimator, info_sample=True)
    observations, rows, rewards = policy_rollout(env, seed=3)
    assert len(rows) == len(reference.t)
    for name, (start, width) in LAYOUT.items():
        ours = rows[:, start : start + width].reshape(reference.t.size, -1)
        np.testing.assert_array_equal(ours, getattr(reference, name).reshape(reference.t.size, -1), err_msg=name)
    np.testing.assert_array_equal(observations[:-1, 0:3], reference.measured_euler)
    np.testing.assert_array_equal(observations[:-1, 3:6], reference.measured_rates)
    np.testing.assert_array_equal(observations[:-1, 9:12], reference.command)
    # The estimate observed is the previous step's.
    np.testing.assert_array_equal(observations[1:, 12:15], reference.estimate)
    # The reward is the attitude error after each step, against numpy's.
    error = reference.command[1:] - reference.euler[1:]
    error[:, 2] = (error[:, 2] + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(rewards[:-1], -(error**2).sum(axis=1), rtol=1e-12, atol=1e-15)


def test_same_seed_rollouts_are_bit_identical_and_seeds_resample() -> None:
    scenario = short("turbulence", 1.0).with_(sensors=uamgpr.Sensors(seed=1))
    env = AttitudeEnv(scenario, "rates", resample_seeds=True, info_sample=True)
    a = policy_rollout(env, seed=11)
    b = policy_rollout(AttitudeEnv(scenario, "rates", resample_seeds=True, info_sample=True), seed=11)
    c = policy_rollout(env, seed=12)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2] == b[2]
    wind = slice(*(lambda s, w: (s, s + w))(*LAYOUT["wind"]))
    assert not np.array_equal(a[1][:, wind], c[1][:, wind]), "another seed, another turbulence"


def test_hover_throttles_hold_the_hover() -> None:
    """The hover trim's throttles, held at the throttle level with no disturbance, keep
    the vehicle level and at rest: every reward ~0 and the rates stay ~0."""
    scenario = short("case1_nominal", 1.0).with_(steps=())
    env = AttitudeEnv(scenario, "throttles", info_sample=True)
    env.reset(seed=0)
    allocation = uamgpr.Allocator(scenario.plant).allocate(-scenario.vehicle.mass * scenario.vehicle.gravity, [0, 0, 0])
    trim = allocation.throttle
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(trim)
        total += float(reward)
        steps += 1
        assert not terminated
        if truncated:
            break
    assert steps == 1000
    assert abs(total) < 1e-12
    assert np.abs(obs[3:6]).max() < 1e-9
    fields = AttitudeEnv.sample_fields(info["sample"])
    np.testing.assert_array_equal(fields["throttle"], trim)


def test_moment_level_flies_our_moments_to_our_throttles() -> None:
    """Our own moment command (both loops, no estimate) at the moment level gives our
    throttles: the flight is uamgpr.simulate's with no estimator."""
    scenario = short("case1", 1.0)
    reference = simulate(scenario)
    env = AttitudeEnv(scenario, "moments", info_sample=True)
    autopilot = scenario.autopilot()
    obs, _ = env.reset()
    for k in range(len(reference.t)):
        out = autopilot.step(obs[0:3], obs[3:6], obs[6:9], obs[9:12])
        obs, _, terminated, truncated, info = env.step(np.clip(out.moment_command, env.action_space.low, env.action_space.high))
        np.testing.assert_array_equal(AttitudeEnv.sample_fields(info["sample"])["throttle"], reference.throttle[k])
    assert truncated and not terminated


def test_a_vectorised_env_runs() -> None:
    scenario = short("case1", 0.2)
    envs = gymnasium.make_vec(ENV_ID, num_envs=3, vectorization_mode="sync", scenario=scenario, level="rates")
    obs, _ = envs.reset(seed=[1, 2, 3])
    assert obs.shape == (3, 12)
    for _ in range(5):
        obs, reward, terminated, truncated, _ = envs.step(np.zeros((3, 3)))
    assert reward.shape == (3,) and not terminated.any()
    envs.close()


def test_a_loss_of_control_terminates_with_the_remaining_cost() -> None:
    """The throttles of a hard roll moment roll the vehicle over: terminated, the step's
    reward is loss_cost per step left (more than any step within the limit can cost), and
    stepping on without a reset is refused."""
    scenario = short("case1_nominal", 3.0)
    env = AttitudeEnv(scenario, "throttles")
    env.reset()
    weight = scenario.vehicle.mass * scenario.vehicle.gravity
    action = uamgpr.Allocator(scenario.plant).allocate(-weight, [2000.0, 0.0, 0.0]).throttle
    for k in range(3000):
        obs, reward, terminated, truncated, info = env.step(action)
        if terminated:
            break
    assert terminated and not truncated
    assert reward == pytest.approx(-loss_cost(scenario) * (3000 - k))
    worst = np.radians([10 + 85, 10 + 85, 180])  # case 1's (10, 10, 0) deg step, at the limit
    assert loss_cost(scenario) == pytest.approx(float(worst @ worst))
    assert "lost" in info
    assert max(abs(obs[0]), abs(obs[1])) > math.radians(60)
    with pytest.raises(ParameterError, match="after the episode ended"):
        env.step(action)


def test_bad_actions_and_levels_are_refused_by_name() -> None:
    env = AttitudeEnv(short("case1", 0.5), "rates")
    with pytest.raises(ParameterError, match="before reset"):
        env.step(np.zeros(3))
    env.reset()
    for bad, problem in (
        (np.zeros(2), "must hold 3 values"),
        (np.array([0.0, np.nan, 0.0]), "NaN or infinite at index 1"),
        (np.array([0.0, 0.0, 5.0]), r"has \[2\] = 5, outside \[-2, 2\]"),
        (np.zeros((3, 1)), "1-D"),
    ):
        with pytest.raises(ParameterError, match=problem) as raised:
            env.step(bad)
        assert raised.value.field == "action"
    # A refused action flies nothing: the episode goes on (and info is light by default).
    _, _, _, _, info = env.step(np.zeros(3))
    assert set(info) == {"time"} and info["time"] == 0.0
    with pytest.raises(ParameterError) as raised:
        AttitudeEnv(short("case1", 0.5), "attitude")
    assert raised.value.field == "level"
    throttles = AttitudeEnv(short("case1", 0.5), "throttles")
    throttles.reset()
    with pytest.raises(ParameterError, match=r"has \[0\] = -0.1, outside \[0, 1\]"):
        throttles.step(np.array([-0.1] + [0.5] * 7))


def test_the_native_transition_refuses_a_negative_loss_cost_and_bad_bounds() -> None:
    from uamgpr import _core
    from uamgpr.sim.flight import flight_arguments

    arguments = flight_arguments(short("case1", 0.5), None)
    with pytest.raises(ParameterError) as raised:
        _core.FlightStepper(**arguments, level="rates", loss_cost=-1.0)
    assert raised.value.field == "loss_cost"
    with pytest.raises(ParameterError, match=r"\[1\] = -1 is below action_low\[1\] = 0") as raised:
        _core.FlightStepper(**arguments, level="rates", action_low=[0, 0, 0], action_high=[1, -1, 1])
    assert raised.value.field == "action_high"
    with pytest.raises(ParameterError) as raised:
        _core.FlightStepper(**arguments, level="yaw")
    assert raised.value.field == "level"
