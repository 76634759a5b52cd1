"""An independent plain-numpy implementation of the closed loop (plant eqs. 1-9, RK4,
the corrected two-loop law, pseudo-inverse allocation). Used by the tests as a
cross-check of the Rust core, and by benches/bench_simulate.py as the speed baseline.
Written from the paper and NOTES.md, sharing no code with the core."""

from __future__ import annotations

import numpy as np


def effectiveness(mass: float = 320.0, lx: float = 2.0, ly: float = 1.0, k: float = 0.85 * 925.0, cq: float = 0.05) -> np.ndarray:
    xs = np.array([lx, lx, lx, lx, -lx, -lx, -lx, -lx])
    ys = np.array([ly, ly, -ly, -ly, -ly, -ly, ly, ly])
    spin = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    return k * np.vstack([-np.ones(8), -ys, xs, spin * cq])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def rotation(q: np.ndarray) -> np.ndarray:
    """Body-to-inertial DCM of the (w, x, y, z) quaternion."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def euler(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
        np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0)),
        np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)),
    ])


def simulate_numpy(
    command: np.ndarray, disturbance: np.ndarray, duration: float, dt: float = 1e-3,
    inertia: np.ndarray | None = None, mass: float = 320.0, g: float = 9.81, tau_a: float = 0.01,
    tau_outer: float = 0.5, tau_inner: float = 0.1,
) -> tuple[np.ndarray, np.ndarray]:
    """Fly a constant attitude `command` from hover; returns (euler history, throttle history)."""
    inertia = np.array([40.0, 240.0, 220.0]) if inertia is None else inertia
    psi = effectiveness()
    pinv = np.linalg.pinv(psi)
    hover = mass * g / (8 * 0.85 * 925.0)
    # state: position 3, velocity 3, quaternion 4, rates 3, rotors 8
    x = np.concatenate([np.zeros(6), [1.0, 0, 0, 0], np.zeros(3), np.full(8, hover)])

    def deriv(x: np.ndarray, u_cmd: np.ndarray) -> np.ndarray:
        v, q, w, rot = x[3:6], x[6:10], x[10:13], x[13:21]
        wrench = psi @ rot
        c = rotation(q)
        dv = -np.cross(w, v) + c.T @ np.array([0, 0, g]) + np.array([0, 0, wrench[0] / mass])
        dq = 0.5 * quat_mul(q, np.concatenate([[0.0], w]))
        dw = (wrench[1:] - np.cross(w, inertia * w)) / inertia + disturbance
        return np.concatenate([c @ v, dv, dq, dw, (u_cmd - rot) / tau_a])

    n = int(round(duration / dt))
    angles = np.empty((n, 3))
    throttles = np.empty((n, 8))
    for k in range(n):
        e = euler(x[6:10])
        p, q, r = x[10:13]
        phi, theta = e[0], e[1]
        err = command - e
        err[2] = (err[2] + np.pi) % (2 * np.pi) - np.pi
        rate_cmd = np.array([
            err[0] / tau_outer - q * np.sin(phi) * np.tan(theta) - r * np.cos(phi) * np.tan(theta),
            err[1] / (tau_outer * np.cos(phi)) + r * np.tan(phi),
            err[2] * np.cos(theta) / (tau_outer * np.cos(phi)) - q * np.tan(phi),
        ])
        ix, iy, iz = inertia
        moment = inertia * (rate_cmd - x[10:13]) / tau_inner + np.array(
            [-(iy - iz) * q * r, -(iz - ix) * p * r, -(ix - iy) * p * q]
        )
        thrust = -mass * g / (np.cos(phi) * np.cos(theta))
        u = np.clip(pinv @ np.concatenate([[thrust], moment]), 0.0, 1.0)
        angles[k], throttles[k] = e, u
        k1 = deriv(x, u)
        k2 = deriv(x + 0.5 * dt * k1, u)
        k3 = deriv(x + 0.5 * dt * k2, u)
        k4 = deriv(x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[6:10] /= np.linalg.norm(x[6:10])
    return angles, throttles
