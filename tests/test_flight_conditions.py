"""Flight conditions (issue 8, "Checks") against independent references.

Every reference here is written out in the test from the standard or from the module
docs' equations (MIL-F-8785C Dryden scales and spectra, CS-25.341 / MIL-HDBK-1797 gust
shapes, the rotor-drag model of ``uam_core::aero``, the baseline's bias τ_o τ_i d, the
data-sheet gyro model), never taken from the library's own helpers.

Long because each flight condition's reference is written out in full beside its check.
"""

from __future__ import annotations

import math
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import fields

import numpy as np
import pytest
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

import uamgpr
from uamgpr import scenarios
from uamgpr.simulation import (
    DisturbanceChange,
    Gust,
    PayloadChange,
    RotorAero,
    RotorFault,
    Scenario,
    Sensors,
    StepCommand,
    Turbulence,
    Wind,
)

FOOT = 0.3048
KNOT = 1852.0 / 3600.0
G = 9.81
MASS = 320.0
INERTIA = (40.0, 240.0, 220.0)
TAU_OUTER, TAU_INNER = 0.5, 0.1


def _same_flight(a: uamgpr.SimulationResult, b: uamgpr.SimulationResult, skip: tuple[str, ...] = ()) -> bool:
    return all(np.array_equal(x, b.arrays()[k]) for k, x in a.arrays().items() if k not in skip)


# ============================================================================ Dryden


def mil_f_8785c(h_m: float, w20: float) -> tuple[np.ndarray, np.ndarray]:
    """σ (m/s) and L (m) for (u, v, w), MIL-F-8785C low altitude, h in ft."""
    h = h_m / FOOT
    base = 0.177 + 0.000823 * h
    l_uv = h / base**1.2 * FOOT
    l_w = h * FOOT
    s_w = 0.1 * w20
    s_uv = s_w / base**0.4
    return np.array([s_uv, s_uv, s_w]), np.array([l_uv, l_uv, l_w])


def dryden_per_hz(f: np.ndarray, sigma: np.ndarray, length: np.ndarray, v: float) -> np.ndarray:
    """One-sided per-Hz spectra S(f) = 2π Φ(2πf) of MIL-F-8785C's one-sided Φ(ω), (3, len(f))."""
    w = 2 * np.pi * f
    out = np.empty((3, len(f)))
    x = (length[0] * w / v) ** 2
    out[0] = sigma[0] ** 2 * 2 * length[0] / (np.pi * v) / (1 + x)
    for k in (1, 2):
        x = (length[k] * w / v) ** 2
        out[k] = sigma[k] ** 2 * length[k] / (np.pi * v) * (1 + 3 * x) / (1 + x) ** 2
    return 2 * np.pi * out


def ned_to_turbulence_axes(ned: np.ndarray, direction_deg: float) -> np.ndarray:
    """(n, 3) NED → (3, n) turbulence axes: u along the heading, v to its right, w down."""
    a = math.radians(direction_deg)
    to_axes = np.array([[math.cos(a), math.sin(a), 0.0], [-math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    return to_axes @ ned.T


MODERATE = dict(intensity="moderate", altitude=30.0, airspeed=10.0, direction_deg=0.0)
DT = 0.01
#: Independent 1 h realisations (seeds 0..HOURS-1) pooled. The relative standard error of
#: a sample variance of a process with autocorrelation ρ over a record T is
#: √((2/T) ∫ρ² dτ): for u (ρ = e^(−|τ|/τ_c), τ_c = L_u/V = 15.2 s) √(2 τ_c/T) = 9.2 % for
#: one hour — one hour cannot resolve 3 %. Over 144 h: u 0.77 %, v 0.61 %, w 0.26 %, so
#: the 3 % tolerance is ≥ 3.9 standard errors.
HOURS = 144
#: Hours whose Welch PSDs are averaged: 30 h × 9 Hann segments of 655 s (50 % overlap);
#: the lowest half-decade band [0.1, 0.32] rad/s holds 22 bins, ≈ 2 % standard error.
PSD_HOURS = 30
NPERSEG = 2**16
ACF_DECIMATE = 10  # the u autocorrelation on a 0.1 s lag grid (τ_c = 15 s)
ACF_LAGS = 600


def _dryden_hour(seed: int) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray | None]:
    x = ned_to_turbulence_axes(Turbulence(**MODERATE, seed=seed).series(3600.0, DT), MODERATE["direction_deg"])
    sq = np.einsum("ij,ij->i", x, x)  # the process is zero-mean by construction
    freqs = psd = None
    if seed < PSD_HOURS:
        freqs, psd = scipy.signal.welch(x, fs=1 / DT, nperseg=NPERSEG, detrend=False, axis=-1)
    u = x[0, ::ACF_DECIMATE]
    nfft = 1 << (2 * len(u) - 1).bit_length()
    spec = np.fft.rfft(u, nfft)
    acf = np.fft.irfft(spec * np.conj(spec), nfft)[:ACF_LAGS] / (len(u) - np.arange(ACF_LAGS))
    return sq / x.shape[1], psd, acf, freqs


@pytest.fixture(scope="module")
def dryden() -> dict:
    # The core releases the GIL while it generates, numpy while it transforms: two threads.
    with ThreadPoolExecutor(max_workers=2) as pool:
        hours = list(pool.map(_dryden_hour, range(HOURS)))
    return {
        "variance": np.mean([h[0] for h in hours], axis=0),
        "psd": np.mean([h[1] for h in hours[:PSD_HOURS]], axis=0),
        "acf": np.mean([h[2] for h in hours], axis=0),
        "freqs": hours[0][3],
    }


def test_dryden_scales_are_mil_f_8785c() -> None:
    turb = Turbulence(**MODERATE, seed=0)
    sigma, length = mil_f_8785c(30.0, 30 * KNOT)
    # By hand: h = 98.43 ft, 0.177 + 0.000823 h = 0.2580, σ_w = 3 kt, L_w = 30 m.
    assert sigma[2] == pytest.approx(1.5433, abs=1e-4)
    assert length[0] == pytest.approx(152.46, abs=0.01)
    s = turb.scales()
    np.testing.assert_allclose(s["sigma"], sigma, rtol=1e-12)
    np.testing.assert_allclose(s["length"], length, rtol=1e-12)
    assert s["speed"] == 10.0
    for name, kt in (("light", 15), ("severe", 45)):
        np.testing.assert_allclose(Turbulence(name, altitude=30.0).scales()["sigma"], mil_f_8785c(30.0, kt * KNOT)[0], rtol=1e-12)
    # Near hover the advection speed is floored.
    assert Turbulence(airspeed=0.2, min_airspeed=1.5).scales()["speed"] == 1.5


@settings(max_examples=40, deadline=None)
@given(h=st.floats(3.048, 304.8), w20=st.floats(0.0, 40.0))
def test_dryden_scales_over_the_altitude_range(h: float, w20: float) -> None:
    sigma, length = mil_f_8785c(h, w20)
    s = Turbulence(w20, altitude=h).scales()
    np.testing.assert_allclose(s["sigma"], sigma, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(s["length"], length, rtol=1e-12)


def test_dryden_variance_within_3_percent(dryden: dict) -> None:
    sigma, _ = mil_f_8785c(30.0, 30 * KNOT)
    ratio = dryden["variance"] / sigma**2
    assert np.all(np.abs(ratio - 1) < 0.03), f"variance / σ² (u, v, w) over {HOURS} h: {ratio}"


def test_dryden_welch_psd_within_10_percent(dryden: dict) -> None:
    sigma, length = mil_f_8785c(30.0, 30 * KNOT)
    f, psd = dryden["freqs"], dryden["psd"]
    ref = dryden_per_hz(f, sigma, length, 10.0)
    omega = 2 * np.pi * f
    edges = np.geomspace(0.1, 10.0, 5)  # half-decade bands over [0.1, 10] rad/s
    errors = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (omega >= lo) & (omega < hi)
        assert band.sum() >= 20
        errors.append(psd[:, band].mean(axis=1) / ref[:, band].mean(axis=1) - 1)
    errors = np.array(errors)
    assert np.all(np.abs(errors) < 0.10), f"band PSD errors (rows: bands, cols: u, v, w):\n{errors}"


def test_dryden_autocorrelation_time_is_l_over_v(dryden: dict) -> None:
    # u: ρ(τ) = exp(−V τ / L_u); it falls to 1/e at τ = L_u / V.
    _, length = mil_f_8785c(30.0, 30 * KNOT)
    rho = dryden["acf"] / dryden["acf"][0]
    k = int(np.argmax(rho < math.exp(-1)))
    lag = (k - 1 + (rho[k - 1] - math.exp(-1)) / (rho[k - 1] - rho[k])) * DT * ACF_DECIMATE
    expected = length[0] / 10.0
    assert abs(lag / expected - 1) < 0.10, f"1/e lag {lag:.3f} s against L_u/V = {expected:.3f} s"
    # And the shape at 0.5 and 2 correlation times (standard error ≈ 0.005).
    for m in (0.5, 2.0):
        assert abs(rho[round(m * expected / (DT * ACF_DECIMATE))] - math.exp(-m)) < 0.03


def test_dryden_seeds_and_axes() -> None:
    a = Turbulence(**MODERATE, seed=11).series(60.0, DT)
    assert a.shape == (6000, 3)
    assert np.array_equal(a, Turbulence(**MODERATE, seed=11).series(60.0, DT))
    b = Turbulence(**MODERATE, seed=12).series(60.0, DT)
    assert not np.any(a == b)
    # The longitudinal axis follows direction_deg: the same noise, rotated to NED.
    rotated = Turbulence(**{**MODERATE, "direction_deg": 30.0}, seed=11).series(60.0, DT)
    np.testing.assert_allclose(ned_to_turbulence_axes(rotated, 30.0).T, a, atol=1e-12)


@pytest.mark.parametrize("altitude", [3.0, 3.04, 305.0, 1000.0, -30.0, float("nan")])
def test_dryden_altitude_outside_the_low_altitude_form(altitude: float) -> None:
    with pytest.raises(uamgpr.ParameterError) as err:
        Turbulence(altitude=altitude)
    assert err.value.field == "turbulence.altitude"


def test_dryden_altitude_range_is_10_to_1000_ft() -> None:
    Turbulence(altitude=10 * FOOT)
    Turbulence(altitude=1000 * FOOT)


# ============================================================================ gusts


def full_gust(t: np.ndarray, onset: float, u: float, h: float, speed: float) -> np.ndarray:
    s = speed * (t - onset)
    return np.where((s >= 0) & (s <= 2 * h), u / 2 * (1 - np.cos(np.pi * s / h)), 0.0)


def ramp_hold_gust(t: np.ndarray, onset: float, u: float, h: float, speed: float) -> np.ndarray:
    s = speed * (t - onset)
    return np.where(s < 0, 0.0, np.where(s <= h, u / 2 * (1 - np.cos(np.pi * s / h)), u))


def test_named_gust_is_the_cs25_one_minus_cosine() -> None:
    sc = scenarios.get("gust")
    r = uamgpr.simulate(sc)
    # 8 m/s from the east (towards the west: −8 on the east axis), H = 30 m at 10 m/s from 2 s.
    ref = full_gust(r.t, 2.0, -8.0, 30.0, 10.0)
    np.testing.assert_allclose(r.wind[:, 1], ref, rtol=0, atol=1e-12)
    assert np.all(r.wind[:, [0, 2]] == 0.0)
    assert np.all(r.wind[(r.t < 2.0) | (r.t > 8.0)] == 0.0)
    assert r.wind[np.argmin(np.abs(r.t - 5.0)), 1] == pytest.approx(-8.0, abs=1e-12)
    # It acts: the vehicle ends up far west of the same flight without the gust.
    calm = uamgpr.simulate(sc.with_(gusts=()))
    assert np.array_equal(r.euler[r.t < 2.0], calm.euler[calm.t < 2.0])
    assert calm.position[-1, 1] - r.position[-1, 1] > 5.0


def test_ramp_and_hold_gust_on_a_mean_wind() -> None:
    mean = Wind(1.0, -2.0, 0.0)
    gust = Gust(onset=1.0, amplitude=(3.0, -2.0, 1.0), length=(20.0, 30.0, 10.0), speed=10.0, shape="ramp_hold")
    r = uamgpr.simulate(Scenario(aero=RotorAero(), wind=mean, gusts=(gust,), duration=6.0))
    g = r.wind - np.array(mean.vector)
    for k, (a, h) in enumerate(zip((3.0, -2.0, 1.0), (20.0, 30.0, 10.0))):
        np.testing.assert_allclose(g[:, k], ramp_hold_gust(r.t, 1.0, a, h, 10.0), rtol=0, atol=1e-12)
        held = r.t >= 1.0 + h / 10.0
        np.testing.assert_allclose(g[held, k], a, rtol=0, atol=1e-12)
        ramp = (r.t >= 1.0) & ~held
        assert np.all(np.diff(g[ramp, k]) * np.sign(a) > 0)  # monotone up to the amplitude
    assert np.all(g[r.t < 1.0] == 0.0)


@settings(max_examples=20, deadline=None)
@given(
    onset=st.floats(0.0, 1.0),
    amp=st.floats(-15.0, 15.0),
    length=st.floats(1.0, 50.0),
    speed=st.floats(2.0, 30.0),
    shape=st.sampled_from(["full", "ramp_hold"]),
)
def test_any_gust_against_its_closed_form(onset: float, amp: float, length: float, speed: float, shape: str) -> None:
    gust = Gust(onset=onset, amplitude=(amp, 0.0, -amp / 3), length=length, speed=speed, shape=shape)
    r = uamgpr.simulate(Scenario(aero=RotorAero(), gusts=(gust,), duration=2.0, rate_hz=500.0))
    ref = full_gust if shape == "full" else ramp_hold_gust
    np.testing.assert_allclose(r.wind[:, 0], ref(r.t, onset, amp, length, speed), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.wind[:, 2], ref(r.t, onset, -amp / 3, length, speed), rtol=0, atol=1e-12)


# ============================================================================ aerodynamics


RHO = 1.225
KD, KFLAP, T_REF, ROTOR_HEIGHT = 6.3, 0.5, MASS * G / 8, 0.25
DRAG_AREA = (1.5, 2.0, 5.0)


def test_rotor_drag_and_flapping_by_hand_in_steady_wind() -> None:
    # Level hover, at rest, every rotor at T_ref (s_i = 1). Per rotor, with v⊥ = 10 m/s of
    # air from ahead: H = −k_d v⊥ = −63 N at 0.25 m above the CG: ρ × H pitches by
    # 0.25 · 63 = 15.75 N·m, flapping adds k_flap · 10 = 5 N·m: 8 · 20.75 = 166 N·m nose up.
    # Drag −½ ρ |v| C_D A v = −91.9 N. From the right the same moments roll left.
    per_rotor = ROTOR_HEIGHT * KD * 10.0 + KFLAP * 10.0
    for wind, axis, sign in ((Wind.from_direction(10.0, 0.0), 0, 1.0), (Wind.from_direction(10.0, 90.0), 1, -1.0)):
        r = uamgpr.simulate(Scenario(aero=RotorAero(), wind=wind, duration=0.01))
        accel = np.zeros(3)
        accel[1 - axis] = sign * 8 * per_rotor / INERTIA[1 - axis]
        np.testing.assert_allclose(r.disturbance[0], accel, rtol=1e-12, atol=1e-12)
        force = -8 * KD * 10.0 - 0.5 * RHO * 10.0 * DRAG_AREA[axis] * 10.0
        # One 1 ms step of v̇ = F/m (gravity tilts in by ~1e-6 of it over the step).
        assert r.velocity[1, axis] == pytest.approx(0.001 * force / MASS, rel=1e-5)
    assert 8 * per_rotor == pytest.approx(166.0)


def _ned_velocity(r: uamgpr.SimulationResult) -> np.ndarray:
    return Rotation.from_euler("ZYX", r.euler[:, ::-1]).apply(r.velocity)


def test_hover_trim_in_a_steady_10_m_s_wind() -> None:
    """The attitude at which the vehicle stands still in 10 m/s from the north.

    Nose north at pitch θ, at rest: the air-relative velocity in body axes is
    v_a = −C_I^B w = (V cos θ, 0, V sin θ). Body forces: thrust (0, 0, −T), H-forces
    −k_d s v_a,x per rotor (s = √(T/8/T_ref), equal thrusts), drag −½ρ V (C_D A) ∘ v_a;
    rotated to NED, north: F_x cos θ + F_z sin θ = 0 and down: −F_x sin θ + F_z cos θ + m g = 0.
    The autopilot has no altitude loop: its collective is T = m_model g / cos θ, so the
    vertical balance fixes the plant mass m_p at which it stands still; the plant gets
    that mass as an (unknown to the autopilot) payload at the CG at t = 0 (no inertia
    change). The H-forces 0.25 m above the CG and the flapping moment pitch the nose up and
    the integral-free loop leaves a bias, so the command is iterated until the achieved
    pitch is θ*.
    """
    v = 10.0

    def body_forces(th: float) -> tuple[float, float]:
        thrust = MASS * G / math.cos(th)
        s = math.sqrt(thrust / 8 / T_REF)
        vx, vz = v * math.cos(th), v * math.sin(th)
        fx = -8 * KD * s * vx - 0.5 * RHO * v * DRAG_AREA[0] * vx
        fz = -thrust - 0.5 * RHO * v * DRAG_AREA[2] * vz
        return fx, fz

    def north(th: float) -> float:
        fx, fz = body_forces(th)
        return fx * math.cos(th) + fz * math.sin(th)

    theta = brentq(north, -0.5, 0.0, xtol=1e-14)  # leaning into the wind: nose down
    fx, fz = body_forces(theta)
    plant_mass = (fx * math.sin(theta) - fz * math.cos(theta)) / G
    assert -12.0 < math.degrees(theta) < -9.0
    assert 0 < plant_mass - MASS < 10.0

    def fly(command: float) -> uamgpr.SimulationResult:
        return uamgpr.simulate(
            Scenario(
                aero=RotorAero(),
                wind=Wind.from_direction(v, 0.0),
                steps=(StepCommand(0.0, 0.0, command, 0.0),),
                events=(PayloadChange(0.0, plant_mass - MASS, (0.0, 0.0, 0.0)),),
                duration=30.0,
            )
        )

    # Secant iteration on the command until the achieved pitch is θ*.
    c0, c1 = theta, theta - math.radians(2.0)
    e0 = fly(c0).euler[-1, 1] - theta
    for _ in range(8):
        r = fly(c1)
        e1 = r.euler[-1, 1] - theta
        if abs(e1) < 1e-7:
            break
        c0, c1, e0 = c1, c1 - e1 * (c1 - c0) / (e1 - e0), e1
    assert abs(e1) < 1e-7, f"achieved pitch not converged: {math.degrees(e1)} deg off"
    last = r.t > r.t[-1] - 5.0
    vel = np.abs(_ned_velocity(r)[last]).max(axis=0)
    assert vel[0] < 0.05 and vel[2] < 0.05, f"|v| (N, E, D) over the last 5 s at θ* = {math.degrees(theta):.4f} deg: {vel}"
    # The bias is the baseline's τ_o τ_i M/I_yy for the rotor-drag and flapping moment by hand.
    s = math.sqrt(MASS * G / math.cos(theta) / 8 / T_REF)
    moment = 8 * s * v * math.cos(theta) * (ROTOR_HEIGHT * KD + KFLAP)
    bias = TAU_OUTER * TAU_INNER * moment / INERTIA[1]
    assert theta - c1 == pytest.approx(bias, rel=1e-3)  # measured 7e-5
    # 2 deg off the trim it does not stand still.
    for off in (-2.0, 2.0):
        rr = fly(c1 + math.radians(off))
        drift = np.abs(_ned_velocity(rr)[rr.t > rr.t[-1] - 5.0, 0]).max()
        assert drift > 0.5, f"θ* {off:+} deg drifts only {drift} m/s"


# ============================================================================ CG offset


def test_named_cg_offset_is_the_documented_passenger() -> None:
    assert scenarios.PASSENGER_CG_OFFSET == pytest.approx((90 / 320 * 0.28, 90 / 320 * 0.07, 0.0), abs=1e-15)
    assert scenarios.get("cg_offset").cg_offset == scenarios.PASSENGER_CG_OFFSET


def test_cg_offset_steady_error_is_tau_outer_tau_inner_d() -> None:
    """Thrust T at the CG offset r: the rotors' moment about the CG gains
    −r × (0, 0, −T) = (y T, −x T, 0), an equivalent d = (y T / I_xx, −x T / I_yy, 0) the
    autopilot does not know. At the equilibrium of the loop (ω = 0, no saturation) the
    outer and inner laws give φ − φ_c = τ_o τ_i d_p and θ − θ_c = τ_o τ_i d_q cos φ, with
    T = m g / (cos φ cos θ) at the achieved tilt: a fixed point solved here. The flight's
    equilibrium is exact up to the transient e^(−10 s/τ_o) ≈ 2e-9 of the 0.08 rad error."""
    x, y, _ = scenarios.PASSENGER_CG_OFFSET
    r = uamgpr.simulate(Scenario(cg_offset=(x, y, 0.0), steps=(StepCommand(0.0),), duration=10.0))
    phi = theta = 0.0
    for _ in range(60):
        thrust = MASS * G / (math.cos(phi) * math.cos(theta))
        dp, dq = y * thrust / INERTIA[0], -x * thrust / INERTIA[1]
        phi, theta = TAU_OUTER * TAU_INNER * dp, TAU_OUTER * TAU_INNER * dq * math.cos(phi)
    np.testing.assert_allclose(r.euler[-1], [phi, theta, 0.0], rtol=0, atol=1e-8)
    np.testing.assert_allclose(r.disturbance[-1], [dp, dq, 0.0], rtol=1e-9, atol=1e-12)
    # The level-thrust hand value (T = m g) is 0.4 % off: far outside the tolerance.
    first_order = TAU_OUTER * TAU_INNER * y * MASS * G / INERTIA[0]
    assert abs(first_order - r.euler[-1, 0]) > 1e-4
    # Passenger forward-right: nose down, right wing down.
    assert math.degrees(phi) == pytest.approx(4.4456, abs=1e-4)
    assert math.degrees(theta) == pytest.approx(-2.9548, abs=1e-4)


# ============================================================================ rotor failure


def _attitude_error_deg(r: uamgpr.SimulationResult) -> np.ndarray:
    return np.degrees(np.abs(r.euler - r.command)).max(axis=1)


def test_rotor_failure_midflight_bounds_and_allocators() -> None:
    sc = scenarios.get("rotor_failure_midflight")
    assert sc.events == (RotorFault(time=3.0, rotor=1, effectiveness=0.0, detection_delay=0.2),)
    out = {}
    for alloc in ("saturation_aware", "pseudo_inverse"):
        r = uamgpr.simulate(sc.with_(allocation=alloc))
        nominal = uamgpr.simulate(scenarios.get("case1_nominal").with_(allocation=alloc))
        before = r.t < 3.0
        assert all(np.array_equal(x[before], nominal.arrays()[k][before]) for k, x in r.arrays().items())
        # The fault acts from the control period starting at 3 s: the state sampled at 3 s
        # is still the fault-free one, the logged disturbance already the lost rotor's
        # moment: rotor 1 at (x, y) = (2, 1) m, spin +1, thrust T₁ gave (−y T₁, x T₁, κ T₁).
        k = int(np.argmax(r.t >= 3.0))
        assert r.t[k] == 3.0 and np.array_equal(r.euler[: k + 1], nominal.euler[: k + 1])
        assert not np.array_equal(r.euler[k + 1], nominal.euler[k + 1])
        t1 = r.throttle[k - 1, 0] * 0.85 * 925.0  # settled: rotor state = command
        lost = np.array([1.0 * t1, -2.0 * t1, -0.05 * t1]) / np.array(INERTIA)
        np.testing.assert_allclose(r.disturbance[k], lost, rtol=1e-5)
        err = _attitude_error_deg(r)
        assert err[r.t < 3.0][-1] < 0.01  # settled on (10, 10, 0) deg when it fails
        above = np.nonzero(err > 0.1)[0]
        out[alloc] = {
            "before_detection": err[(r.t >= 3.0) & (r.t < 3.2)].max(),
            "peak": err[r.t >= 3.0].max(),
            "settle": r.t[above[-1] + 1] - 3.2,  # below 0.1 deg for good, s after detection
            "final": err[-1],
        }
    sa, pi = out["saturation_aware"], out["pseudo_inverse"]
    msg = f"saturation-aware {sa}, pseudo-inverse + clip {pi}"
    # Measured (saturation-aware): 9.85 deg by detection at 3.2 s, peak 15.09 deg at 3.34 s
    # (roll), below 0.1 deg for good 2.13 s after detection. The stated bound: 16.5 deg,
    # 2.5 s. (Within 2 s is not reachable with the paper's gains: the recovery from the
    # 15 deg peak runs on the outer loop's τ_o = 0.5 s.)
    assert sa["before_detection"] < 10.5, msg
    assert sa["peak"] < 16.5, msg
    assert sa["settle"] < 2.5, msg
    assert sa["final"] < 1e-3, msg
    # Pseudo-inverse + clip (measured: peak 19.94 deg, 2.48 s) is worse on both counts.
    assert pi["peak"] > 1.2 * sa["peak"], msg
    assert pi["settle"] > sa["settle"], msg
    assert pi["final"] < 1e-3, msg


# ============================================================================ sensors


def test_gyro_noise_density_and_bias_random_walk() -> None:
    n_density, k_walk, dt = 0.01, 0.005, 0.01  # deg/s/√Hz, deg/s/√s, s
    sensors = Sensors(gyro_noise_density=n_density, gyro_bias_random_walk=k_walk, gyro_bias=(0.1, -0.2, 0.3), seed=7)
    err, bias = sensors.gyro_errors(3600.0, dt)
    assert err.shape == bias.shape == (360_000, 3)
    np.testing.assert_array_equal(bias[0], [0.1, -0.2, 0.3])
    white = err - bias
    density = white.std(axis=0) * math.sqrt(dt) / n_density  # standard error 0.1 %
    assert np.all(np.abs(density - 1) < 0.05), f"noise density / N: {density}"
    rho1 = (white[1:] * white[:-1]).mean(axis=0) / white.var(axis=0)
    assert np.all(np.abs(rho1) < 4 / math.sqrt(len(white))), "gyro noise not white"
    # Var(b(t+Δ) − b(t)) = K² Δ: Δ = one step (standard error 0.1 %) and Δ = 1 s
    # (non-overlapping, pooled over the axes: 10 800 increments, 0.7 %).
    slopes = []
    for lag in (1, 100):
        inc = bias[lag::lag] - bias[:-lag:lag]
        slopes.append(math.sqrt((inc**2).mean() / (lag * dt)) / k_walk)
    assert all(abs(s - 1) < 0.05 for s in slopes), f"random-walk slope / K at Δ = 0.01 s, 1 s: {slopes}"
    # Overlapping Allan deviation of the rate: N²/τ + K² τ / 3.
    angle = np.vstack([np.zeros((1, 3)), np.cumsum(err, axis=0) * dt])
    for m in (1, 10, 100):
        tau = m * dt
        d = angle[2 * m :] - 2 * angle[m:-m] + angle[: -2 * m]
        adev = np.sqrt((d**2).mean(axis=0) / (2 * tau**2))
        ref = math.sqrt(n_density**2 / tau + k_walk**2 * tau / 3)
        assert np.all(np.abs(adev / ref - 1) < 0.05), f"Allan deviation at τ = {tau} s: {adev / ref}"


def test_flight_gyro_is_the_same_model() -> None:
    sensors = Sensors(gyro_noise_density=0.01, gyro_bias_random_walk=0.005, gyro_bias=(0.1, -0.2, 0.3), seed=7)
    sc = scenarios.get("case1_nominal").with_(sensors=sensors, duration=2.0)
    r = uamgpr.simulate(sc)
    err, _ = sensors.gyro_errors(2.0, 1e-3)
    np.testing.assert_allclose(r.measured_rates - r.rates, np.radians(err), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(r.measured_euler, r.euler)


def test_attitude_noise_and_bias() -> None:
    sigma, b = 0.05, (0.1, -0.05, 0.2)  # deg
    sc = scenarios.get("case1_nominal").with_(sensors=Sensors(attitude_noise=sigma, attitude_bias=b, seed=3), duration=10.0)
    r = uamgpr.simulate(sc)
    e = r.measured_euler - r.euler
    # 10 000 samples per axis: standard error of the std 0.7 %, of the mean σ/√n.
    ratio = e.std(axis=0) / math.radians(sigma)
    assert np.all(np.abs(ratio - 1) < 0.05), f"attitude noise std / configured: {ratio}"
    np.testing.assert_allclose(e.mean(axis=0), np.radians(b), rtol=0, atol=5 * math.radians(sigma) / math.sqrt(len(e)))
    np.testing.assert_array_equal(r.measured_rates, r.rates)


def test_measurement_delay() -> None:
    k = 7
    base = scenarios.get("case1_nominal").with_(duration=2.0)
    r = uamgpr.simulate(base.with_(sensors=Sensors(delay_steps=k)))
    np.testing.assert_array_equal(r.measured_euler[k:], r.euler[:-k])
    np.testing.assert_array_equal(r.measured_rates[k:], r.rates[:-k])
    np.testing.assert_array_equal(r.measured_euler[:k], np.broadcast_to(r.euler[0], (k, 3)))
    # The autopilot flies on the delayed measurement.
    assert not np.array_equal(r.euler, uamgpr.simulate(base).euler)


# ============================================================================ determinism


def test_same_seed_same_flight_different_seed_different_flight() -> None:
    sc = scenarios.get("turbulence").with_(sensors=Sensors.adis16470(seed=0))
    a, b = uamgpr.simulate(sc), uamgpr.simulate(sc)
    for name, x in a.arrays().items():
        assert x.tobytes() == b.arrays()[name].tobytes(), name
    other_turbulence = uamgpr.simulate(sc.with_(turbulence=Turbulence(**{**MODERATE, "direction_deg": 180.0}, seed=1)))
    assert not np.any(other_turbulence.wind[1:] == a.wind[1:])
    assert not np.array_equal(other_turbulence.euler, a.euler)
    other_sensors = uamgpr.simulate(sc.with_(sensors=Sensors.adis16470(seed=1)))
    np.testing.assert_array_equal(other_sensors.wind, a.wind)
    assert not np.array_equal(other_sensors.measured_rates, a.measured_rates)
    # The flight's turbulence is Turbulence.series on the integration grid.
    turb = sc.turbulence.series(sc.duration, 1e-3)
    np.testing.assert_allclose(a.wind - np.array(sc.wind.vector), turb, rtol=0, atol=1e-12)


# ============================================================================ TOML


KITCHEN_SINK = Scenario(
    name="kitchen_sink",
    description="every model at once",
    aero=RotorAero(rotor_height=0.3, drag_area=(1.0, 2.5, 4.0)),
    wind=Wind(1.0, 2.0, 0.5),
    gusts=(Gust(1.0, (1.0, 2.0, 3.0), (10.0, 20.0, 30.0), 5.0, "ramp_hold"), Gust(2.0, (0.0, -1.0, 0.0))),
    turbulence=Turbulence(7.5, 50.0, 3.0, 0.5, 45.0, 2**40),
    sensors=Sensors(0.01, 0.001, (0.1, 0.0, 0.0), 0.02, (0.0, 0.1, 0.0), 3, 9),
    events=(
        RotorFault(1.0, 3, 0.5, 0.1),
        PayloadChange(2.0, -10.0, (0.1, 0.0, 0.2)),
        DisturbanceChange(3.0, rate=(0.1, 0.0, 0.0), wind=Wind(0.0, 3.0, 0.0)),
        DisturbanceChange(3.5, wind=Wind(0.0, 0.0, 0.0)),
    ),
    cg_offset=(0.01, 0.02, 0.03),
    failed_rotors=(5,),
    allocation="pseudo_inverse",
    steps=(StepCommand.degrees(0.0, 5.0, 5.0, 5.0), StepCommand.degrees(1.5, -5.0, 0.0, 0.0)),
    duration=4.0,
    rate_hz=500.0,
    substeps=2,
)
ALL_SCENARIOS = [*scenarios.names(), "kitchen_sink"]


def _scenario(name: str) -> Scenario:
    return KITCHEN_SINK if name == "kitchen_sink" else scenarios.get(name)


@pytest.mark.parametrize("name", ALL_SCENARIOS)
def test_toml_round_trip(name: str, tmp_path) -> None:
    sc = _scenario(name)
    for back in (Scenario.from_toml(sc.to_toml()), Scenario.from_toml(sc.save_toml(tmp_path / f"{name}.toml"))):
        assert back.to_dict() == sc.to_dict()
        for f in fields(Scenario):
            assert getattr(back, f.name) == getattr(sc, f.name), f.name
        assert back == sc
    if name in ("kitchen_sink", "turbulence", "rotor_failure_midflight"):
        assert _same_flight(uamgpr.simulate(back), uamgpr.simulate(sc))


@pytest.mark.parametrize("name", ALL_SCENARIOS)
def test_toml_round_trip_is_equal(name: str) -> None:
    sc = _scenario(name)
    assert Scenario.from_toml(sc.to_toml()) == sc
    assert sc.with_(gains=uamgpr.AutopilotGains(tau_outer=(0.5, 0.5, 0.4))) != sc


def _insert_after(text: str, anchor: str, new: str) -> str:
    assert anchor in text
    return text.replace(anchor, anchor + new, 1)


def _two_events() -> Scenario:
    return scenarios.get("rotor_failure_midflight").with_(
        events=(RotorFault(3.0, 1), PayloadChange(4.0, -10.0, (0.0, 0.0, 0.0)))
    )


def _gust_length(text: str) -> str:
    return re.sub(r"length = \[[^\]]*\]", "length = -1.0", text, count=1)



# (id, scenario, edit of its to_toml text, field prefix, what the named line must contain)
BAD_TOML = [
    ("unknown_key", "gust", lambda t: _insert_after(t, "duration = 10.0\n", "bogus = 1\n"), "bogus", "bogus"),
    ("unknown_key_in_table", "gust", lambda t: _insert_after(t, "[aero]\n", "foo = 2\n"), "aero.foo", "foo"),
    ("wrong_type", "gust", lambda t: t.replace("duration = 10.0", 'duration = "ten"'), "duration", "duration"),
    ("wrong_type_in_table", "gust", lambda t: t.replace("speed = 10.0", 'speed = "fast"'), "gusts[0].speed", "speed"),
    ("whole_number_expected", "gust", lambda t: t.replace("substeps = 1", "substeps = 1.5"), "substeps", "substeps"),
    ("negative_gust_length", "gust", _gust_length, "gusts[0].length", "length"),
    ("nan", "gust", lambda t: t.replace("duration = 10.0", "duration = nan"), "duration", "duration"),
    ("nan_in_table", "gust", lambda t: t.replace("rotor_height = 0.25", "rotor_height = nan"), "aero.rotor_height", "rotor_height"),
    ("rotor_9_in_events_tables", "two_events", lambda t: t.replace("rotor = 1", "rotor = 9"), "events[0].rotor", "rotor"),
    pytest.param(
        "unsorted_events", "two_events", lambda t: t.replace("time = 4.0", "time = 1.0"), "events", "events",
        ),
    pytest.param(
        "rotor_9_inline", "rotor_failure_midflight", lambda t: t.replace("rotor = 1", "rotor = 9"),
        "events[0].rotor", "rotor", ),
    pytest.param(
        "nan_in_inline_step", "gust", lambda t: t.replace("yaw = 0.0 }", "yaw = nan }"), "steps[0].yaw", "yaw",
        ),
]  # fmt: skip


@pytest.mark.parametrize(("case", "source", "edit", "key", "line_has"), BAD_TOML, ids=[
    c.values[0] if hasattr(c, "values") else c[0] for c in BAD_TOML
])  # fmt: skip
def test_bad_toml_names_the_key_and_its_line(case: str, source: str, edit, key: str, line_has: str, monkeypatch) -> None:
    sc = _two_events() if source == "two_events" else scenarios.get(source)
    text = edit(sc.to_toml())
    assert text != sc.to_toml()

    def flown(*args, **kwargs):
        raise AssertionError("a flight was started while loading")

    monkeypatch.setattr(uamgpr._core, "simulate", flown)
    with pytest.raises(uamgpr.ParameterError) as err:
        Scenario.from_toml(text)
    field = err.value.field
    assert field.startswith(key), field
    line = re.search(r"line (\d+)\)", field)
    assert line, f"{field!r} names no line"
    assert line_has in text.splitlines()[int(line.group(1)) - 1], (field, text.splitlines()[int(line.group(1)) - 1])


def test_toml_wind_without_aero_names_aero() -> None:
    with pytest.raises(uamgpr.ParameterError) as err:
        Scenario.from_toml("duration = 2.0\n\n[wind]\nnorth = 1.0\n")
    assert err.value.field.startswith("aero"), err.value.field


# ============================================================================ switched off


def test_switched_off_models_change_nothing() -> None:
    case1 = scenarios.get("case1")
    plain = uamgpr.simulate(case1)
    for variant in (
        case1.with_(sensors=Sensors(), aero=None),
        case1.with_(sensors=Sensors(seed=123)),
        case1.with_(cg_offset=(0.0, 0.0, 0.0), gusts=(), events=()),
    ):
        assert _same_flight(uamgpr.simulate(variant), plain)
    # Wind through an aerodynamic model with every coefficient zero moves nothing.
    dead = RotorAero(rotor_drag=0.0, flapping=0.0, air_density=0.0)
    windy = uamgpr.simulate(case1.with_(aero=dead, wind=Wind(5.0, -3.0, 1.0)))
    assert _same_flight(windy, plain, skip=("wind",))
    np.testing.assert_array_equal(windy.wind, np.broadcast_to([5.0, -3.0, 1.0], windy.wind.shape))
    np.testing.assert_array_equal(plain.wind, 0.0)
    np.testing.assert_array_equal(plain.measured_euler, plain.euler)
    # Case 1's uncompensated roll bias: τ_o τ_i d_p = 0.5 · 0.1 · 50 = 2.5 deg.
    last = plain.t > plain.t[-1] - 1.0
    roll_bias = np.degrees(plain.euler[last, 0] - plain.command[last, 0]).mean()
    assert abs(roll_bias - 2.5) < 1e-3, roll_bias


# ============================================================================ construction


CONSTRUCTION_ERRORS = [
    ("failed_rotor_9", lambda: Scenario(failed_rotors=(9,)), "failed_rotors[0]"),
    ("allocation", lambda: Scenario(allocation="foo"), "allocation"),
    ("vehicle_none", lambda: Scenario(vehicle=None), "vehicle"),
    ("fault_rotor_0", lambda: RotorFault(time=1, rotor=0), "rotor_fault.rotor"),
    ("fault_rotor_9", lambda: RotorFault(time=1, rotor=9), "rotor_fault.rotor"),
    ("fault_effectiveness", lambda: RotorFault(time=1, rotor=2, effectiveness=1.5), "rotor_fault.effectiveness"),
    ("negative_gust_length", lambda: Gust(onset=0, amplitude=(1, 1, 1), length=-1), "gust.length"),
    ("nan_gust", lambda: Gust(onset=0, amplitude=(1, float("nan"), 1)), "gust.amplitude[1]"),
    ("events_out_of_order", lambda: Scenario(events=(RotorFault(3.0, 1), PayloadChange(1.0, -3.0))), "events"),
    ("wind_without_aero", lambda: Scenario(wind=Wind(1.0, 0.0, 0.0)), "aero"),
    ("gust_without_aero", lambda: Scenario(gusts=(Gust(0.0, (1.0, 0.0, 0.0)),)), "aero"),
    ("turbulence_without_aero", lambda: Scenario(turbulence=Turbulence()), "aero"),
    ("wind_event_without_aero", lambda: Scenario(events=(DisturbanceChange(1.0, wind=Wind(1.0, 0.0, 0.0)),)), "aero"),
    ("nan_duration", lambda: Scenario(duration=float("nan")), "duration"),
    ("negative_noise", lambda: Sensors(gyro_noise_density=-1.0), "sensors.gyro_noise_density"),
    ("long_delay", lambda: Sensors(delay_steps=65), "sensors.delay_steps"),
]


@pytest.mark.parametrize(("case", "make", "field"), CONSTRUCTION_ERRORS, ids=[c[0] for c in CONSTRUCTION_ERRORS])
def test_bad_input_is_refused_at_construction(case: str, make, field: str) -> None:
    with pytest.raises(uamgpr.ParameterError) as err:
        make()
    assert err.value.field == field


def test_cli_lists_and_flies_scenarios_and_scenario_files(tmp_path: Path) -> None:
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "uamgpr.cli", "scenarios"], capture_output=True, text=True, check=True)
    listed = [line.split()[0] for line in out.stdout.splitlines()]
    assert listed == uamgpr.scenarios.names()
    toml = tmp_path / "gust.toml"
    uamgpr.scenarios.get("gust").with_(duration=1.0).save_toml(toml)
    npz = tmp_path / "gust.npz"
    run = subprocess.run([sys.executable, "-m", "uamgpr.cli", "simulate", str(toml), "--out", str(npz)],
                         capture_output=True, text=True)  # fmt: skip
    assert run.returncode == 0, run.stderr
    data = np.load(npz)
    assert data["wind"].shape == (1000, 3) and str(data["scenario"]) == "gust"
    bad = tmp_path / "bad.toml"
    bad.write_text(toml.read_text().replace("duration = 1.0", "duration = -1.0"))
    run = subprocess.run([sys.executable, "-m", "uamgpr.cli", "simulate", str(bad), "--out", str(tmp_path / "b.npz")],
                         capture_output=True, text=True)  # fmt: skip
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and "line" in run.stderr and "duration" in run.stderr
    assert not (tmp_path / "b.npz").exists()


def test_wind_steps_repeated_flies_case_2_twice_in_a_steady_wind() -> None:
    # Issue 18's scenario of learning by experience: case 2's commands, then the same again
    # 25 s later, in a steady wind through the rotor aerodynamics. A controller without
    # memory in a time-invariant environment flies both passes alike: the baseline's error
    # against the disturbance-free flight is the same over each pass to 1 %.
    from uamgpr.sim.scenarios import CASE2_STEPS

    sc = uamgpr.scenarios.get("wind_steps_repeated")
    assert sc.duration == 50.0 and sc.aero is not None and sc.turbulence is None and not sc.gusts
    first, second = sc.steps[:5], sc.steps[5:]
    assert first == CASE2_STEPS
    assert [(s.time - 25.0, s.roll, s.pitch, s.yaw) for s in second] == [(s.time, s.roll, s.pitch, s.yaw) for s in first]
    flight = uamgpr.simulate(sc)
    free = uamgpr.simulate(sc.disturbance_free())
    e = np.degrees(flight.euler[:, :2] - free.euler[:, :2])
    half = flight.t < 25.0
    rmse = [float(np.sqrt(np.mean(np.sum(e[m] ** 2, axis=1)))) for m in (half, ~half)]
    assert rmse[0] > 1.0, "the wind should disturb the vehicle"
    assert abs(rmse[1] / rmse[0] - 1.0) < 0.01, rmse
