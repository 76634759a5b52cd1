"""Figures (matplotlib, optional: ``pip install 'uamgpr[plot]'``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import IO, Any

import numpy as np

from ._io import atomic_write
from .simulation import SimulationResult

__all__ = ["plot_attitude", "plot_case"]


_STYLE = {
    "nominal": {"color": "0.45", "ls": ":", "lw": 1.6},
    "baseline": {"color": "tab:red", "ls": "-", "lw": 1.2},
    "observer": {"color": "tab:blue", "ls": "-", "lw": 1.2},
    "gpr": {"color": "tab:green", "ls": "-", "lw": 1.5},
}
_LABELS = ("roll φ", "pitch θ", "yaw ψ")


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: str | os.PathLike[str]) -> Path:
    def write(f: IO[bytes]) -> None:
        fig.savefig(f, format="png", dpi=120)

    try:
        return atomic_write(path, write)
    finally:
        _pyplot().close(fig)


def plot_case(
    flights: dict[str, SimulationResult],
    attitude_path: str | os.PathLike[str],
    estimates_path: str | os.PathLike[str],
    title: str,
) -> tuple[Path, Path]:
    """The paper's Fig. 5(a)/6 (attitude against command for every controller) and
    Fig. 5(b) (observer and GPR disturbance estimates against the truth, GPR ±2σ)."""
    plt = _pyplot()
    any_flight = next(iter(flights.values()))
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7), constrained_layout=True)
    for i, ax in enumerate(axes):
        ax.plot(any_flight.t, np.degrees(any_flight.command[:, i]), "k--", lw=1, label="command")
        for name, r in flights.items():
            ax.plot(r.t, np.degrees(r.euler[:, i]), label=name, **_STYLE.get(name, {}))
        ax.set_ylabel(f"{_LABELS[i]} (deg)")
        ax.grid(alpha=0.3)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside upper center", ncol=5, fontsize=8)
    fig.suptitle(f"{title}: attitude")
    axes[-1].set_xlabel("time (s)")
    attitude = _save(fig, attitude_path)

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7), constrained_layout=True)
    for i, ax in enumerate(axes):
        truth = flights.get("gpr", any_flight)
        ax.plot(truth.t, np.degrees(truth.disturbance[:, i]), "k-", lw=1, label="true disturbance")
        if "observer" in flights:
            r = flights["observer"]
            ax.plot(r.t, np.degrees(r.estimate[:, i]), label="observer", **_STYLE["observer"])
        if "gpr" in flights:
            r = flights["gpr"]
            mean, sd = np.degrees(r.estimate[:, i]), np.degrees(np.sqrt(r.estimate_variance[:, i]))
            ax.fill_between(r.t, mean - 2 * sd, mean + 2 * sd, color="tab:green", alpha=0.2, label="GPR ±2σ")
            ax.plot(r.t, mean, label="GPR", **_STYLE["gpr"])
        ax.set_ylabel(f"d {_LABELS[i].split()[0]} (deg/s²)")
        ax.grid(alpha=0.3)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside upper center", ncol=4, fontsize=8)
    fig.suptitle(f"{title}: disturbance estimates")
    axes[-1].set_xlabel("time (s)")
    return attitude, _save(fig, estimates_path)


def plot_attitude(result: SimulationResult, path: str | os.PathLike[str]) -> Path:
    """Roll, pitch and yaw against their commands (deg), written atomically as PNG."""
    plt = _pyplot()

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6.5), constrained_layout=True)
    for i, (ax, label) in enumerate(zip(axes, ("roll φ", "pitch θ", "yaw ψ"))):
        ax.plot(result.t, np.degrees(result.command[:, i]), "k--", lw=1, label="command")
        ax.plot(result.t, np.degrees(result.euler[:, i]), lw=1.5, label="response")
        ax.set_ylabel(f"{label} (deg)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best")
    axes[0].set_title(result.scenario.description or result.scenario.name)
    axes[-1].set_xlabel("time (s)")
    return _save(fig, path)
