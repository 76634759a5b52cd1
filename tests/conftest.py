"""Shared fixtures."""

from __future__ import annotations

import numpy as np
import pytest

import uamgpr


@pytest.fixture(scope="session")
def paper() -> uamgpr.VehicleParams:
    return uamgpr.VehicleParams()


def effectiveness_by_hand(p: uamgpr.VehicleParams, failed: tuple[int, ...] = ()) -> np.ndarray:
    """Ψ of eq. 52 written out independently from NOTES.md's rotor layout."""
    lx, ly = p.arm
    signs = [(1, 1), (1, 1), (1, -1), (1, -1), (-1, -1), (-1, -1), (-1, 1), (-1, 1)]
    k = p.coaxial_efficiency * p.thrust_max
    psi = np.zeros((4, 8))
    for i, (sx, sy) in enumerate(signs):
        if i + 1 in failed:
            continue
        spin = (-1) ** (i + 1 + 1)  # (-1)^(i+1) with the 1-based index i+1
        x, y = sx * lx, sy * ly
        psi[:, i] = k * np.array([-1.0, -y, x, spin * p.torque_coefficient])
    return psi
