"""f32 against f64 compensator over whole flights (issue 12, item 7): the attitude
difference that ``uamgpr.reproduce.precision_metrics`` reports, bounded by a derived
bound.

The derivation (first order in the difference, about the f64 flight). The two flights
differ only in the compensator's precision: at each step the f32 estimate is
d̂₃₂ = d̂(x₃₂) + ρ, with |ρ| ≤ E(t) (``f32_bounds.gp_mean``: the f32 rounding of the
mean, its inputs rounded to f32 included) and x₃₂ − x the difference of the GP inputs
between the flights: attitude Δa and body velocity Δv (the commands are the same). So
|Δd̂(t)| ≤ E(t) + L_a(t)|Δa(t)| + L_v(t)|Δv(t)|, with L the sums of |∂μ/∂x_k| over those
inputs (``gp_mean_gradient``, along the f64 flight; ∞-norms over the axes). The
autopilot linearises each axis into the cascade Δa = −(Î/I) Δd̂ / (s² + (Î/I) s/τ_i +
(Î/I)/(τ_o τ_i)) (plant inertia I, model Î; case 2: I = (1 ± 0.3) Î), whose impulse
response h gives |Δa(t)| ≤ ∫₀ᵗ |h(t − s)| |Δd̂(s)| ds. The body velocity follows the
attitude through gravity and the tilt-compensated thrust, |Δv̇| ≤ c_g |Δa| with c_g the
largest row sum of |∂(−g sin θ, g cos θ sin φ, g cos θ cos φ − g/(cos φ cos θ))/∂(φ, θ)|
over the flight (ω × v is neglected: the rates are small in these step responses).
A nonnegative b(t) satisfying b = |h| * (E + L_a b + L_v c_g ∫b), stepped forward at the
control rate, bounds |Δa| by the comparison principle (the kernel is nonnegative)."""

from __future__ import annotations

import numpy as np
import pytest

from f32_bounds import gp_mean, gp_mean_gradient
from uamgpr import scenarios
from uamgpr.export import core_parts
from uamgpr.metrics import AXES
from uamgpr.reproduce import PRECISION_CASES, precision_metrics, run_case


def impulse_response(tau_o: float, tau_i: float, ratio: float, dt: float, n: int) -> np.ndarray:
    """h(t) at t = k dt of 1 / (s² + a s + b), a = ratio/τ_i, b = ratio/(τ_o τ_i), times
    the input gain `ratio` (closed form, real or complex poles)."""
    a, b = ratio / tau_i, ratio / (tau_o * tau_i)
    t = np.arange(n) * dt
    disc = a * a / 4 - b
    if disc > 0:
        r = np.sqrt(disc)
        h = (np.exp((-a / 2 + r) * t) - np.exp((-a / 2 - r) * t)) / (2 * r)
    else:
        wd = np.sqrt(-disc) if disc < 0 else 1e-12
        h = np.exp(-a / 2 * t) * np.sin(wd * t) / wd
    return ratio * h


def derived_bound(result) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The bound b(t) (rad) on the attitude difference over the f64 flight of ``result``."""
    flight = result.flights["gpr"]
    scenario = result.scenario
    dt = float(flight.t[1] - flight.t[0])
    n = len(flight.t)
    parts = [core_parts(m) for m in result.models]
    euler, velocity, command = flight.measured_euler, flight.velocity, flight.command
    E = np.zeros(n)
    La = np.zeros(n)
    Lv = np.zeros(n)
    for a in range(3):
        x = np.column_stack([velocity, euler, command[:, a]])
        _, bound = gp_mean(parts[a], x)
        grad = np.abs(gp_mean_gradient(parts[a], x))
        E = np.maximum(E, bound)
        Lv = np.maximum(Lv, grad[:, 0:3].sum(axis=1))
        La = np.maximum(La, grad[:, 3:6].sum(axis=1))
    g = scenario.vehicle.gravity
    phi, theta = flight.euler[:, 0], flight.euler[:, 1]
    rows = np.stack([
        g * np.abs(np.cos(theta)),
        g * (np.abs(np.cos(theta) * np.cos(phi)) + np.abs(np.sin(theta) * np.sin(phi))),
        g * (np.abs(np.cos(theta) * np.sin(phi)) + np.abs(np.sin(phi) / (np.cos(phi) ** 2 * np.cos(theta))))
        + g * (np.abs(np.sin(theta) * np.cos(phi)) + np.abs(np.sin(theta) / (np.cos(phi) * np.cos(theta) ** 2))),
    ])  # fmt: skip
    c_g = float(rows.max())
    # The worst axis: every axis's cascade, |h| elementwise largest.
    errors = np.broadcast_to(np.atleast_1d(np.asarray(scenario.disturbance.inertia_error, dtype=float)), (3,))
    kernel = np.zeros(n)
    for a in range(3):
        h = impulse_response(scenario.gains.tau_outer[a], scenario.gains.tau_inner[a], 1.0 / (1.0 + errors[a]), dt, n)
        kernel = np.maximum(kernel, np.abs(h) * dt)
    b = np.zeros(n)
    v = 0.0  # ∫ c_g b
    forcing = np.zeros(n)  # E + L_a b + L_v v at each step
    for k in range(n):
        forcing[k] = E[k] + La[k] * (b[k - 1] if k else 0.0) + Lv[k] * v
        b[k] = float(np.dot(kernel[: k + 1][::-1], forcing[: k + 1]))
        v += c_g * b[k] * dt
    return b


@pytest.fixture(scope="module")
def results() -> dict[str, object]:
    return {case: run_case(case, n_restarts=1, controllers=("nominal", "gpr")) for case in PRECISION_CASES}


@pytest.mark.parametrize("case", PRECISION_CASES)
def test_f32_compensator_attitude_difference_within_the_derived_bound(case: str, results) -> None:  # type: ignore[no-untyped-def]
    result = results[case]
    metrics = precision_metrics(result)
    bound_deg = float(np.degrees(derived_bound(result).max()))
    worst = max(metrics[a]["max_attitude_difference_deg"] for a in AXES)
    print(
        f"{case}: max attitude difference f32 vs f64 compensator "
        + ", ".join(f"{a} {metrics[a]['max_attitude_difference_deg']:.3g} deg (RMS "
                    f"{metrics[a]['rms_attitude_difference_deg']:.3g})" for a in AXES)
        + f"; derived bound {bound_deg:.3g} deg"
    )  # fmt: skip
    for axis in AXES:
        m = metrics[axis]
        assert 0.0 <= m["rms_attitude_difference_deg"] <= m["max_attitude_difference_deg"]
    # The f32 compensator does change the flight (the comparison is not of a flight with
    # itself), and by no more than the bound.
    assert worst > 0.0
    assert worst <= bound_deg


def test_reproduce_scenarios_are_the_precision_cases() -> None:
    assert set(PRECISION_CASES) <= set(scenarios.names())


def test_gpr_dtype_float32_binding(results) -> None:  # type: ignore[no-untyped-def]
    """The f32 compensator from Python: its estimate is the f32 models' mean at the
    inputs rounded to f32 (numpy, from the f32 models' parts), bad arguments name the
    field, and it pickles with its dtype."""
    import pickle

    from uamgpr import _core
    from uamgpr.data import DEFAULT_FEATURES
    from uamgpr.errors import ParameterError

    models = results["case1"].models
    cores32 = [m.to_core("float32") for m in models]
    est = _core.Estimator.gpr(cores32, list(DEFAULT_FEATURES), dtype="float32")
    euler, rates, velocity, command = [0.1, -0.05, 0.2], [0.0, 0.0, 0.0], [1.0, 0.5, -0.2], [0.15, 0.1, 0.3]
    mean, _ = est.estimate(euler, rates, velocity, command)
    rounded = lambda v: np.asarray(v, dtype=np.float32).astype(np.float64)  # noqa: E731
    for a in range(3):
        _, (dtype, parts) = cores32[a].__reduce__()
        assert dtype == "float32"
        x = np.concatenate([rounded(velocity), rounded(euler), rounded(command)[a : a + 1]])[None, :]
        mu, bound = gp_mean(parts, x)
        # The core's f32 result is the f32 model's exact mean within the f32 rounding bound
        # (the parts are f32 numbers already, so their rounding terms are zero or over-count).
        assert abs(mean[a] - mu[0]) <= bound[0], (a, mean[a], mu[0], bound[0])
    with pytest.raises(ParameterError, match="models must be float32 core models"):
        _core.Estimator.gpr([m.to_core() for m in models], list(DEFAULT_FEATURES), dtype="float32")
    with pytest.raises(ParameterError, match="models must be float64 core models"):
        _core.Estimator.gpr(cores32, list(DEFAULT_FEATURES))
    with pytest.raises(ParameterError, match="dtype must be 'float64' or 'float32'"):
        _core.Estimator.gpr(cores32, list(DEFAULT_FEATURES), dtype="float16")
    back = pickle.loads(pickle.dumps(est))
    assert back == est and back != _core.Estimator.gpr([m.to_core() for m in models], list(DEFAULT_FEATURES))


def test_metrics_markdown_has_the_precision_table() -> None:
    from uamgpr.reproduce import write_metrics_markdown

    by_axis = {a: {"max_attitude_difference_deg": 2e-6, "rms_attitude_difference_deg": 1e-6} for a in AXES}
    text = write_metrics_markdown({"precision": {"case1": by_axis}})
    assert "## f32 against f64 compensator" in text
    assert "| case1 | roll | 2.000e-06 | 1.000e-06 |" in text
    assert "## precision" not in text
