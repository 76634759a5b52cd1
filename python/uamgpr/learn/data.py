"""The paper's GP training data (section 3.2, eqs. 38 and 41): fly the plant with the
baseline autopilot (no compensation) through random step commands, differentiate the
measured body rates, subtract what the autopilot's model explains, and draw N samples.

Target (eq. 41, corrected), per axis, in rad/s²::

    y = ω̇_numerical − [(I_yy − I_zz)/I_xx · q r, (I_zz − I_xx)/I_yy · p r,
                        (I_xx − I_yy)/I_zz · p q] − M / I

with the *model's* inertia (so an inertia error of the plant shows up in y, as the paper's
case 2 intends) and M the moment the rotors were asked for after allocation,
``moment_command − unallocated[:, 1:]``. ω̇ is the central difference of the recorded
rates, (ω(t + h) − ω(t − h)) / 2h with h = 1 / ``record_hz``.

Actuator lag (``actuator_model=True``, the default): the rotors follow their commands with
the first-order lag τ_a of :class:`~uamgpr.VehicleParams`, so right after a step the
moment acting on the vehicle is not yet the allocated one. Since the central difference
is exactly the mean of ω̇ over [t − h, t + h], M is then replaced by the mean over the same
window of the allocated moment passed through that lag (zero-order hold, the plant's own
model; the flight computer knows its commands at the control rate). Without it the
targets carry errors of up to several hundred deg/s² in the first tens of milliseconds
after each step; with it, a few thousandths of a deg/s² (rotor-speed, gyroscopic and
rounding terms of order h²).

Sampling: the paper draws its N points at random from the flight and leaves the rest
open. By default each command is held ``hold`` = 5 s and points are drawn only from the
last 2 s of each hold (``settle`` = 3 s, six outer-loop time constants). With an inertia
error the lumped disturbance the model sees depends on the moment being applied, which
the inputs of eq. 38 do not see; quasi-steady samples teach the GP the value it must hold
on every step (with ``settle=0`` the case-2 steady errors reach several tenths of a
degree). ``settle=0`` draws from anywhere in the flight.

Inputs (eq. 38, default): body velocity (u, v, w), Euler angles (φ, θ, ψ) and the axis's
attitude command (φ_c, θ_c or ψ_c). Other available features: p, q, r, phi_c, theta_c,
psi_c, the axis's rate, and the acting moment (see :data:`FEATURES` and
:data:`STRUCTURE_FEATURES`, from :mod:`uamgpr.learn.features`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from .._core import AutopilotGains, VehicleParams
from ..errors import ParameterError
from ..sim.conditions import Disturbance, StepCommand
from ..sim.flight import DEFAULT_MAX_SAMPLES, SimulationResult, simulate
from ..sim.metrics import AXES
from ..sim.scenario import Scenario
from ..validation import finite
from .features import DEFAULT_FEATURES, FEATURES, STRUCTURE_FEATURES
from .model_file import TrainingContext

__all__ = [
    "AXES", "DEFAULT_FEATURES", "FEATURES", "STRUCTURE_FEATURES", "AxisDataset", "PaperDataset",
    "acting_moment", "paper_dataset",
]  # fmt: skip

FloatArray = npt.NDArray[np.float64]



@dataclass(frozen=True, eq=False)
class AxisDataset:
    """Training data of one axis: ``GaussianProcess().fit(ds.X, ds.y, context=ds.context)``.

    ``X`` (N, len(features)) in SI units (m/s, rad, rad/s); ``y`` (N,) the eq. 41 target
    in rad/s²; ``disturbance`` (N,) the true disturbance at the same samples as the
    autopilot's model sees it (for checks); ``t`` (N,) sample times (s); ``vehicle`` and
    ``gains``: the controller's vehicle model and gains the training flight flew with.
    ``context`` is what a model fitted to it records (``fit(ds.X, ds.y,
    context=ds.context)``).
    """

    axis: str
    features: tuple[str, ...]
    X: FloatArray
    y: FloatArray
    disturbance: FloatArray
    t: FloatArray
    vehicle: VehicleParams
    gains: AutopilotGains

    @property
    def context(self) -> TrainingContext:
        """The features, vehicle, gains and axis, as a model file records them."""
        return TrainingContext(self.features, self.vehicle, self.gains, self.axis)


@dataclass(frozen=True, eq=False)
class PaperDataset:
    """One data set per axis, drawn at the same sample times, and the flight they came from."""

    roll: AxisDataset
    pitch: AxisDataset
    yaw: AxisDataset
    flight: SimulationResult = field(repr=False)

    def __getitem__(self, axis: str) -> AxisDataset:
        if axis not in AXES:
            raise KeyError(f"axis must be one of {AXES}, got {axis!r}")
        ds: AxisDataset = getattr(self, axis)
        return ds

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter((self.roll, self.pitch, self.yaw))


def acting_moment(moment: FloatArray, dt: float, tau: float) -> FloatArray:
    """The moment acting at the start of every control step as the model sees it, the
    moment features of :data:`FEATURES`: m₀ = 0, m_{k+1} = c_k + (m_k − c_k) e^{−dt/τ}
    with ``moment[k]`` = c_k the allocated moment held over step k (the recursion of the
    core's ``GpEstimator``)."""
    a = math.exp(-dt / tau) if tau > 0 else 0.0
    out = np.empty_like(moment)
    state = np.zeros(moment.shape[1])
    for k in range(moment.shape[0]):
        out[k] = state
        c = moment[k]
        state = c + (state - c) * a
    return out


def _lagged_window_mean(moment: FloatArray, acting: FloatArray, dt: float, tau: float, k: int) -> FloatArray:
    """Mean over [t_i − k·dt, t_i + k·dt] of the moment acting on the vehicle, for every
    control step i, when the allocated moment ``moment[j]`` is held over [t_j, t_j + dt]
    and the rotors follow it with a first-order lag τ from ``acting[j]``, the moment acting
    at t_j (:func:`acting_moment`). NaN where the window leaves the flight."""
    g = tau / dt * (1.0 - math.exp(-dt / tau))
    n = moment.shape[0]
    interval_mean = moment + (acting - moment) * g
    csum = np.vstack([np.zeros((1, moment.shape[1])), np.cumsum(interval_mean, axis=0)])
    out = np.full_like(moment, np.nan)
    i = np.arange(k, n - k)
    out[i] = (csum[i + k] - csum[i - k]) / (2 * k)
    return out


def paper_dataset(
    disturbance: Disturbance | None = None,
    *,
    n_points: int = 50,
    seed: int = 0,
    n_steps: int = 8,
    hold: float = 5.0,
    max_angle_deg: float = 30.0,
    control_rate_hz: float = 1000.0,
    record_hz: float = 100.0,
    gyro_noise_std: float = 0.0,
    features: Sequence[str] = DEFAULT_FEATURES,
    scenario: Scenario | None = None,
    actuator_model: bool = True,
    settle: float = 3.0,
) -> PaperDataset:
    """Fly, record and sample the paper's training data (see the module docs).

    ``disturbance``: what differs between model and plant (default: none; the paper's
    case 1 is ``Disturbance.constant_deg(50, 50, 0)``). The flight: ``n_steps`` step
    commands, ``hold`` s apart, roll, pitch and yaw each drawn stratified over
    ±``max_angle_deg`` (one per slice of width 2·max/n_steps, in random order;
    ``numpy.random.default_rng(seed)``), flown at
    ``control_rate_hz``; recorded at ``record_hz`` (must divide the control rate);
    ``gyro_noise_std`` (rad/s) white noise on the recorded rates (same generator).
    ``n_points`` samples drawn without replacement from the recorded ones (same
    generator), from the recorded samples at least ``settle`` s after the latest step
    command. ``scenario``: a base scenario for the vehicle, gains and allocation
    (its steps, duration and rate are replaced).
    """
    feats = tuple(features)
    unknown = [f for f in feats if f not in FEATURES]
    if not feats or unknown:
        raise ParameterError("features", f"must be a non-empty subset of {FEATURES}, got unknown {unknown}")
    if int(n_points) != n_points or n_points < 1:
        raise ParameterError("n_points", "must be an integer >= 1")
    if int(n_steps) != n_steps or n_steps < 1:
        raise ParameterError("n_steps", "must be an integer >= 1")
    # Checked, not converted: the arithmetic below uses the values as given.
    finite("hold", hold, low=0.0, strict_low=True)
    if not finite("max_angle_deg", max_angle_deg, low=0.0) < 85:
        raise ParameterError("max_angle_deg", f"must be in [0, 85), got {max_angle_deg!r}")
    if not finite("settle", settle, low=0.0) < hold:
        raise ParameterError("settle", f"must be shorter than hold ({hold!r} s), got {settle!r}")
    finite("gyro_noise_std", gyro_noise_std, low=0.0)
    finite("record_hz", record_hz, low=0.0, strict_low=True)
    finite("control_rate_hz", control_rate_hz, low=0.0, strict_low=True)
    k = round(control_rate_hz / record_hz)
    if k < 1 or abs(k * record_hz - control_rate_hz) > 1e-9 * control_rate_hz:
        raise ParameterError(
            "record_hz", f"({record_hz}) must divide control_rate_hz ({control_rate_hz}) into a whole number"
        )

    samples = n_steps * hold * control_rate_hz
    if samples > DEFAULT_MAX_SAMPLES:
        raise ParameterError(
            "hold",
            f"gives a training flight of {samples:.3e} control steps (n_steps · hold · control_rate_hz), more than "
            f"{DEFAULT_MAX_SAMPLES}: shorten the holds or fly fewer steps",
        )
    rng = np.random.default_rng(seed)
    # Stratified: on every axis one command in each of n_steps equal slices of
    # ±max_angle_deg, in random order, so that the range is covered.
    strata = np.stack([rng.permutation(int(n_steps)) for _ in range(3)], axis=1)
    angles = ((strata + rng.uniform(size=(int(n_steps), 3))) / n_steps * 2.0 - 1.0) * max_angle_deg
    steps = tuple(StepCommand.degrees(i * hold, *angles[i]) for i in range(int(n_steps)))
    base = scenario if scenario is not None else Scenario(name="gp_training")
    sc = base.with_(
        steps=steps,
        duration=n_steps * hold,
        rate_hz=control_rate_hz,
        disturbance=disturbance if disturbance is not None else base.disturbance,
    )
    flight = simulate(sc)

    dt = 1.0 / control_rate_hz
    h = k * dt
    inertia = np.array(sc.vehicle.inertia)  # the model's, not the plant's
    allocated = flight.moment_command - flight.unallocated[:, 1:]
    tau = sc.vehicle.actuator_time_constant
    acting_all = acting_moment(allocated, dt, tau)
    if actuator_model:
        moment = _lagged_window_mean(allocated, acting_all, dt, tau, k)
    else:
        moment = allocated

    rec = np.arange(0, flight.t.shape[0], k)  # recorded control steps
    rates = flight.rates[rec].copy()
    if gyro_noise_std > 0:
        rates += rng.normal(0.0, gyro_noise_std, size=rates.shape)
    # Central differences on the recorded samples; the first and last have none.
    inner = np.arange(1, rec.shape[0] - 1)
    idx = rec[inner]
    keep = np.ones(idx.shape[0], dtype=bool)
    if actuator_model:
        keep &= np.all(np.isfinite(moment[idx]), axis=1)
    if settle > 0:
        keep &= np.mod(flight.t[idx], hold) >= settle
    inner, idx = inner[keep], idx[keep]
    if inner.shape[0] < n_points:
        raise ParameterError(
            "n_points",
            f"is {n_points}, but the flight gives {inner.shape[0]} usable samples, fewer than n_points: "
            "fly longer (n_steps, hold) or record faster",
        )
    w = rates[inner]
    wdot = (rates[inner + 1] - rates[inner - 1]) / (2 * h)
    p, q, r = w[:, 0], w[:, 1], w[:, 2]
    ixx, iyy, izz = inertia
    gyro = np.stack([(iyy - izz) / ixx * q * r, (izz - ixx) / iyy * p * r, (ixx - iyy) / izz * p * q], axis=1)
    target = wdot - gyro - moment[idx] / inertia

    chosen = np.sort(rng.choice(inner.shape[0], size=int(n_points), replace=False))
    rows = idx[chosen]
    wc = w[chosen]
    acting = acting_all[rows]
    columns = {
        "u": flight.velocity[rows, 0],
        "v": flight.velocity[rows, 1],
        "w": flight.velocity[rows, 2],
        "phi": flight.euler[rows, 0],
        "theta": flight.euler[rows, 1],
        "psi": flight.euler[rows, 2],
        "p": wc[:, 0],
        "q": wc[:, 1],
        "r": wc[:, 2],
        "phi_c": flight.command[rows, 0],
        "theta_c": flight.command[rows, 1],
        "psi_c": flight.command[rows, 2],
        "moment_l": acting[:, 0],
        "moment_m": acting[:, 1],
        "moment_n": acting[:, 2],
    }

    def axis_set(a: int, name: str) -> AxisDataset:
        per_axis = {"command": flight.command[rows, a], "rate": wc[:, a], "moment": acting[:, a]}
        cols = [per_axis[f] if f in per_axis else columns[f] for f in feats]
        return AxisDataset(
            axis=name,
            features=feats,
            X=np.ascontiguousarray(np.stack(cols, axis=1), dtype=np.float64),
            y=np.ascontiguousarray(target[chosen, a], dtype=np.float64),
            disturbance=np.ascontiguousarray(flight.disturbance[rows, a], dtype=np.float64),
            t=flight.t[rows].copy(),
            vehicle=sc.vehicle,
            gains=sc.gains,
        )

    return PaperDataset(axis_set(0, "roll"), axis_set(1, "pitch"), axis_set(2, "yaw"), flight)
