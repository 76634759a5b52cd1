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


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "slow: minutes-long (a fresh virtual environment); run with UAMGPR_SLOW=1, as CI does"
    )


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    import os

    if os.environ.get("UAMGPR_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow: set UAMGPR_SLOW=1 (CI=true in tests/check.sh) to run it")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)
