"""Figures (matplotlib, optional: ``pip install 'uamgpr[plot]'``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import IO

import numpy as np

from ._io import atomic_write
from .simulation import SimulationResult

__all__ = ["plot_attitude"]


def plot_attitude(result: SimulationResult, path: str | os.PathLike[str]) -> Path:
    """Roll, pitch and yaw against their commands (deg), written atomically as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6.5), constrained_layout=True)
    for i, (ax, label) in enumerate(zip(axes, ("roll φ", "pitch θ", "yaw ψ"))):
        ax.plot(result.t, np.degrees(result.command[:, i]), "k--", lw=1, label="command")
        ax.plot(result.t, np.degrees(result.euler[:, i]), lw=1.5, label="response")
        ax.set_ylabel(f"{label} (deg)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best")
    axes[0].set_title(result.scenario.description or result.scenario.name)
    axes[-1].set_xlabel("time (s)")

    def write(f: IO[bytes]) -> None:
        fig.savefig(f, format="png", dpi=120)

    try:
        return atomic_write(path, write)
    finally:
        plt.close(fig)
