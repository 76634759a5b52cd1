"""Derived bounds on what single precision changes: a first-order forward error analysis
of the f32 computation against the exact (f64) one, done alongside the f64 values in
numpy, operation by operation as the core computes them.

Unit roundoff u = 2⁻²⁴. Every f32 input and parameter carries a relative rounding error
≤ u; every + − × ÷ adds u·|result|; sin and cos (the platform's sinf/cosf, < 1 ulp) add
2u·|result|; the core's f32 exp (within 2 ulp of expf in its tests, expf within 1 ulp)
adds 6u·|result|. Errors propagate to first order (|Δ(ab)| ≤ |b||Δa| + |a||Δb| + u|ab|,
…); the neglected O(u²) terms are below 1e-14 relative. The bounds are evaluated at the
f64 values, which differ from the f32 ones by the bounded error itself (a second-order
effect).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

U = 2.0**-24


@dataclass(frozen=True)
class Err:
    """A value computed in f64 and a bound on the error of its f32 computation."""

    v: np.ndarray
    e: np.ndarray

    @staticmethod
    def input(x: Any) -> Err:
        """An input or parameter rounded to f32 (exact values, e.g. 0, get 0 error)."""
        v = np.asarray(x, dtype=np.float64)
        exact = v.astype(np.float32).astype(np.float64) == v
        return Err(v, np.where(exact, 0.0, U * np.abs(v)))

    @staticmethod
    def exact(x: Any) -> Err:
        v = np.asarray(x, dtype=np.float64)
        return Err(v, np.zeros_like(v))

    def __add__(self, o: Err) -> Err:
        v = self.v + o.v
        return Err(v, self.e + o.e + U * np.abs(v))

    def __sub__(self, o: Err) -> Err:
        v = self.v - o.v
        return Err(v, self.e + o.e + U * np.abs(v))

    def __neg__(self) -> Err:
        return Err(-self.v, self.e)

    def __mul__(self, o: Err) -> Err:
        v = self.v * o.v
        return Err(v, np.abs(o.v) * self.e + np.abs(self.v) * o.e + U * np.abs(v))

    def __truediv__(self, o: Err) -> Err:
        v = self.v / o.v
        return Err(v, self.e / np.abs(o.v) + np.abs(v) * o.e / np.abs(o.v) + U * np.abs(v))

    def sin(self) -> Err:
        v = np.sin(self.v)
        return Err(v, np.abs(np.cos(self.v)) * self.e + 2 * U * np.abs(v))

    def cos(self) -> Err:
        v = np.cos(self.v)
        return Err(v, np.abs(np.sin(self.v)) * self.e + 2 * U * np.abs(v))


def one() -> Err:
    return Err.exact(1.0)


def gp_mean(parts: dict[str, Any], x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The GP mean at the raw queries ``x`` (steps × dim) from the model's exported parts,
    computed here in numpy (f64), and a bound on the error of the core's f32 computation
    of it, the queries and parts rounded to f32 (the f32 model is the f64 one's parts
    rounded: α is not re-solved):

    q_k = 1/(√2 s_k ℓ_k) (relative error 6u), z_ik = x̃_ik/(√2 ℓ_k) (5u),
    z*_k = (x_k − o_k) q_k, d_ik = z_ik − z*_k, s_i = Σ_k d_ik² ((dim + 1) u s_i for the
    squares and the running sum), e_i = exp(−s_i) (e_i Δs_i + 6u e_i), w_i = α_i σ_f² s_y
    (5u), μ = m₀ + Σ_i w_i e_i summed in 8 lanes and pairwise (each term through at most
    ⌈n/8⌉ + 4 additions), so

    |Δμ| ≤ Σ_i (|w_i| Δe_i + 6u |w_i e_i|) + (⌈n/8⌉ + 4) u Σ_i |w_i e_i| + u |m₀| + u |μ|:

    the condition of the mean is Σ_i |w_i e_i| against |μ − m₀|, and the inputs' rounding
    enters through Δd_ik (|q_k|(u|x_k| + u|o_k| + u|x_k − o_k|) + 7u|z*_k| + 5u|z_ik| +
    u|d_ik|), amplified by 2|d_ik| e_i |w_i|."""
    X = np.asarray(parts["inputs"], dtype=np.float64)  # n × dim, normalised
    n, dim = X.shape
    ell = np.asarray(parts["length_scales"], dtype=np.float64)[:dim]
    off = np.asarray(parts["input_offset"], dtype=np.float64)
    scale = np.asarray(parts["input_scale"], dtype=np.float64)
    q = 1.0 / (np.sqrt(2.0) * scale * ell)
    z = X / (np.sqrt(2.0) * ell)  # n × dim
    x = np.asarray(x, dtype=np.float64)
    zs = (x - off) * q  # steps × dim
    dzs = np.abs(q) * U * (np.abs(x) + np.abs(off) + np.abs(x - off)) + 7 * U * np.abs(zs)
    d = z[None, :, :] - zs[:, None, :]  # steps × n × dim
    dd = 5 * U * np.abs(z)[None, :, :] + dzs[:, None, :] + U * np.abs(d)
    s = np.sum(d * d, axis=2)
    ds = np.sum(2 * np.abs(d) * dd, axis=2) + (dim + 1) * U * s
    e = np.exp(-s)
    de = e * ds + 6 * U * e
    w = np.asarray(parts["alpha"], dtype=np.float64) * parts["signal_variance"] * parts["output_scale"]
    t = w[None, :] * e
    m0 = float(parts["output_offset"])
    mu = m0 + t.sum(axis=1)
    depth = -(-n // 8) + 4
    bound = (
        np.sum(np.abs(w)[None, :] * de + 6 * U * np.abs(t), axis=1)
        + depth * U * np.abs(t).sum(axis=1)
        + U * abs(m0)
        + U * np.abs(mu)
    )
    return mu, bound


def gp_mean_gradient(parts: dict[str, Any], x: np.ndarray) -> np.ndarray:
    """∂μ/∂x (steps × dim) of the GP mean at the raw queries ``x``, in closed form:
    ∂μ/∂x_k = Σ_i w_i e_i · 2 (z_ik − z*_k) q_k."""
    X = np.asarray(parts["inputs"], dtype=np.float64)
    n, dim = X.shape
    ell = np.asarray(parts["length_scales"], dtype=np.float64)[:dim]
    off = np.asarray(parts["input_offset"], dtype=np.float64)
    scale = np.asarray(parts["input_scale"], dtype=np.float64)
    q = 1.0 / (np.sqrt(2.0) * scale * ell)
    z = X / (np.sqrt(2.0) * ell)
    zs = (np.asarray(x, dtype=np.float64) - off) * q
    d = z[None, :, :] - zs[:, None, :]
    e = np.exp(-np.sum(d * d, axis=2))
    w = np.asarray(parts["alpha"], dtype=np.float64) * parts["signal_variance"] * parts["output_scale"]
    return np.einsum("sn,snk->sk", w[None, :] * e, 2 * d) * q


def gp_queries(inputs: np.ndarray, features: Sequence[str]) -> list[np.ndarray]:
    """Each axis's GP inputs from recorded steps (time, dt, euler, rates, velocity,
    command per row), for the paper's features (u v w phi theta psi command)."""
    assert tuple(features) == ("u", "v", "w", "phi", "theta", "psi", "command")
    euler, velocity, command = inputs[:, 2:5], inputs[:, 8:11], inputs[:, 11:14]
    return [np.column_stack([velocity, euler, command[:, a]]) for a in range(3)]


def autopilot(
    inputs: np.ndarray, estimate: np.ndarray, estimate_error: np.ndarray, vehicle: Any, gains: Any
) -> dict[str, Err]:
    """The autopilot's rate command, moment command and thrust (uam_core::Autopilot::step,
    eqs. 13-36, in the core's order of operations) from recorded steps and the estimate
    d̂ with its error bound, with every input and parameter rounded to f32."""
    phi, theta, psi = (Err.input(inputs[:, 2 + i]) for i in range(3))
    p, q, r = (Err.input(inputs[:, 5 + i]) for i in range(3))
    cmd = [Err.input(inputs[:, 11 + i]) for i in range(3)]
    inv_tau_o = [one() / Err.input(t) for t in gains.tau_outer]
    inv_tau_i = [one() / Err.input(t) for t in gains.tau_inner]
    sp, cp, st, ct = phi.sin(), phi.cos(), theta.sin(), theta.cos()
    tan_theta = st / ct
    inv_cp = one() / cp
    # |ψ_c − ψ| < π in these flights: the wrap subtracts 2π·0, exactly.
    assert np.all(np.abs(inputs[:, 13] - inputs[:, 4]) < np.pi)
    error = [cmd[0] - phi, cmd[1] - theta, cmd[2] - psi]
    gain = [inv_tau_o[0], inv_tau_o[1] * inv_cp, inv_tau_o[2] * ct * inv_cp]
    tan_phi = sp * inv_cp
    bias = [(-q) * sp * tan_theta - r * cp * tan_theta, r * tan_phi, (-q) * tan_phi]
    rate_command = [g * x + b for g, x, b in zip(gain, error, bias)]
    tilt = cp * ct
    rates = [p, q, r]
    d_hat = [Err(estimate[:, a], estimate_error[:, a]) for a in range(3)]
    accel = [inv_tau_i[a] * (rate_command[a] - rates[a]) - d_hat[a] for a in range(3)]
    ix, iy, iz = (Err.input(v) for v in vehicle.inertia)
    inertia_bias = [-(iy - iz) * q * r, -(iz - ix) * p * r, -(ix - iy) * p * q]
    moment = [i * a + b for i, a, b in zip((ix, iy, iz), accel, inertia_bias)]
    thrust = (-Err.input(vehicle.mass)) * Err.input(vehicle.gravity) / tilt
    stack = lambda xs: Err(np.column_stack([x.v for x in xs]), np.column_stack([x.e for x in xs]))  # noqa: E731
    return {"rate_command": stack(rate_command), "moment_command": stack(moment), "thrust_command": thrust}


def throttle_bound(psi: np.ndarray, wrench: Err) -> np.ndarray:
    """A bound on the f32 error of Ψ⁺w (steps × 8) for the wrench w = (thrust, moment) and
    its error bound, Ψ (4 × 8) the effectiveness. The core computes X = H⁻¹Ψ, H = ΨΨᵀ, in
    f32 at start-up (a Cholesky solve of the 4 × 4 normal equations) and u = Xᵀw each
    step. Three parts, first order:

    * Ψ's f32 entries (k·(−1, −y, x, ±c_τ), k = η T_max: relative error ≤ 5u) move X by
      ΔX = H⁻¹ΔΨ(I − ΨᵀX) − XΔΨᵀX, so |ΔX| ≤ 5u (|H⁻¹||Ψ||I − ΨᵀX| + |X||Ψ|ᵀ|X|);
    * the solve: forming H (sums of 8 products, γ₈|Ψ||Ψ|ᵀ), the Cholesky factor (γ₅) and
      two triangular solves (γ₄ each) are backward stable with |ΔH_ij| ≤ 21u √(H_ii H_jj)
      (Cauchy-Schwarz on |Ψ||Ψ|ᵀ and |L||L|ᵀ), so with D = diag(H)^(−1/2) and
      H_s = DHD, ‖D⁻¹Δx_j‖ ≤ ‖H_s⁻¹‖₂ · 21u · 4 · ‖D⁻¹x_j‖ for each column x_j of X, and
      its part of Δu_j = Δx_jᵀw is at most that times ‖Dw‖ (scaling-invariant: no
      condition number of the unequilibrated Ψ);
    * u = Xᵀw: |X|ᵀΔw for the wrench's error and γ₄|X|ᵀ|w| for the product."""
    H = psi @ psi.T
    X = np.linalg.solve(H, psi)  # 4 × 8, Xᵀ = Ψ⁺
    Hinv = np.linalg.inv(H)
    dX = 5 * U * (np.abs(Hinv) @ np.abs(psi) @ np.abs(np.eye(8) - psi.T @ X) + np.abs(X) @ np.abs(psi).T @ np.abs(X))
    d = 1.0 / np.sqrt(np.diag(H))
    Hs = d[:, None] * H * d[None, :]
    solve = 84 * U / np.linalg.eigvalsh(Hs).min() * np.linalg.norm(X / d[:, None], axis=0)  # per rotor
    w, dw = wrench.v, wrench.e
    absX = np.abs(X)
    return (
        dw @ absX
        + 4 * U * (np.abs(w) @ absX)
        + np.abs(w) @ dX
        + np.linalg.norm(w * d[None, :], axis=1)[:, None] * solve[None, :]
    )
