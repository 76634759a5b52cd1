"""Figures (matplotlib, optional: ``pip install 'uamgpr[plot]'``).

The figures of ``uamgpr reproduce`` reproduce the paper's Fig. 5(a) (case 1: attitude
with the nominal, baseline, observer and GPR controllers), Fig. 5(b) (case 1: the
observer's and the GPR's disturbance estimates against the true disturbance) and
Fig. 6 (case 2, plant inertia ±30 %: attitude; its estimates in the layout of Fig. 5(b)).
Each names the paper figure in its title.

Conventions (the paper's where it gives them, the rest chosen so that every curve shows
even where curves coincide, as the nominal, observer and GPR responses of case 1 do):

* the nonlinear disturbance observer is a green dashed line (the paper, section 4), drawn
  above the others so that its dashes show over a curve it coincides with;
* the GPR is a solid blue line; its ±2σ band (latent standard deviation) is drawn in a
  panel of its own, around the GPR estimate's error, where it is not a hair's width;
* the nominal response (no disturbance) and the true disturbance are wide light lines
  underneath, so that a controller that reproduces them shows as a thin line inside a
  band; the baseline (no compensation) is solid red; the command is dotted black;
* the left column is the whole run, the right column(s) the first second after the first
  step, where the transient (the paper's point) is.

Files are written atomically with the user's umask in the format their suffix names:
``.png``, ``.pdf`` or ``.svg`` (anything else is a :class:`~uamgpr.errors.ParameterError`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np

from .._io import atomic_write
from ..errors import ParameterError
from ..learn.controllers import controller_colour
from ..sim.conditions import DisturbanceChange
from ..sim.flight import SimulationResult

__all__ = [
    "FIGURE_FORMATS",
    "PAPER_FIGURES",
    "STYLES",
    "attitude_figure",
    "estimates_figure",
    "flight_figure",
    "plot_attitude",
    "plot_case",
    "save_figure",
]

#: Suffixes a figure can be written as (matplotlib's Agg backend writes each natively).
FIGURE_FORMATS = (".png", ".pdf", ".svg")

#: Line styles by series (matplotlib keyword arguments); see the module docs. A
#: controller's colour is the registry's (:func:`~uamgpr.learn.controllers.controller_colour`),
#: the same in every figure.
STYLES: dict[str, dict[str, Any]] = {
    "command": {"color": "black", "ls": ":", "lw": 1.2, "zorder": 6},
    "nominal": {"color": controller_colour("nominal"), "ls": "-", "lw": 4.5, "zorder": 2, "solid_capstyle": "butt"},
    "baseline": {"color": controller_colour("baseline"), "ls": "-", "lw": 1.5, "zorder": 3},
    "gpr": {"color": controller_colour("gpr"), "ls": "-", "lw": 1.5, "zorder": 4},
    "observer": {"color": controller_colour("observer"), "ls": "--", "lw": 1.6, "zorder": 5},
    "observer_fast": {"color": controller_colour("observer_fast"), "ls": "-.", "lw": 1.5, "zorder": 5},
    "indi": {"color": controller_colour("indi"), "ls": (0, (1, 1)), "lw": 1.8, "zorder": 5},
    "hybrid": {"color": controller_colour("hybrid"), "ls": "-", "lw": 1.4, "zorder": 6},
    "hybrid_indi": {"color": controller_colour("hybrid_indi"), "ls": "-", "lw": 1.3, "zorder": 6},
    "online": {"color": controller_colour("online"), "ls": (0, (4, 1.5)), "lw": 1.5, "zorder": 7},
    "truth": {"color": controller_colour("truth"), "ls": "-", "lw": 5.0, "zorder": 2, "solid_capstyle": "butt"},
    "error": {"color": "navy", "ls": "-", "lw": 1.1, "zorder": 4},
    "band": {"color": "tab:blue", "alpha": 0.25, "lw": 0, "zorder": 1},
    "response": {"color": "tab:blue", "ls": "-", "lw": 1.6, "zorder": 4},
}

#: Legend text by series.
LABELS = {
    "command": "command",
    "nominal": "nominal (disturbance-free, no compensation)",
    "baseline": "baseline (disturbance, no compensation)",
    "observer": "nonlinear disturbance observer (Chen 2004)",
    "gpr": "GPR compensation",
    "observer_fast": "observer, L = 30/s",
    "indi": "INDI (Butterworth-filtered acceleration, rotor lag modelled)",
    "hybrid": "hybrid: GP feed-forward + observer on the residual",
    "hybrid_indi": "hybrid_indi: GP feed-forward + INDI on the residual",
    "online": "online: hybrid learning in flight",
    "truth": "true disturbance (as the autopilot's model sees it)",
    "gpr_estimate": "GPR estimate (posterior mean)",
    "error": "GPR estimate − true disturbance",
    "band": "GPR ±2σ (latent standard deviation)",
}

#: The first title line of each case's (attitude, estimates) figure: the paper figure it
#: reproduces. The paper shows case 2's attitude only (Fig. 6); its estimates are drawn
#: as Fig. 5(b) draws case 1's.
PAPER_FIGURES: dict[str, tuple[str, str]] = {
    "case1": ("Paper Fig. 5(a): attitude response", "Paper Fig. 5(b): disturbance estimates"),
    "case2_plus30": (
        "Paper Fig. 6: attitude response",
        "Disturbance estimates in the setting of paper Fig. 6 (drawn as Fig. 5(b))",
    ),
    "case2_minus30": (
        "Paper Fig. 6: attitude response",
        "Disturbance estimates in the setting of paper Fig. 6 (drawn as Fig. 5(b))",
    ),
}

_AXES = ("roll φ", "pitch θ", "yaw ψ")
_DISTURBANCES = ("$d_p$", "$d_q$", "$d_r$")
#: Length of the transient panel after the first step (s).
TRANSIENT_S = 1.0
#: The controllers drawn, in order (``truth``, the floor, is in the tables only: its
#: attitude would hide under the others').
_ORDER = ("nominal", "baseline", "observer", "observer_fast", "indi", "gpr", "hybrid", "hybrid_indi", "online")


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_format(path: str | os.PathLike[str], what: str = "path") -> str:
    """The matplotlib format of ``path`` from its suffix (``png``, ``pdf`` or ``svg``)."""
    suffix = Path(path).suffix.lower()
    if suffix not in FIGURE_FORMATS:
        raise ParameterError(
            what, f"must end in {', '.join(FIGURE_FORMATS)} (the figure's format), got {os.fspath(path)!r}"
        )
    return suffix[1:]


def save_figure(fig: Any, path: str | os.PathLike[str]) -> Path:
    """Write ``fig`` to ``path`` in the format of its suffix, atomically, and close it."""
    fmt = figure_format(path)

    def write(f: IO[bytes]) -> None:
        fig.savefig(f, format=fmt, dpi=130)

    try:
        return atomic_write(path, write)
    finally:
        _pyplot().close(fig)


def _first_window(flights: Mapping[str, SimulationResult]) -> tuple[float, float]:
    """The transient panel: the second after the first step, or after the first
    disturbance change when the flight has one (``disturbance_change``)."""
    any_flight = next(iter(flights.values()))
    changes = [
        e.time for r in flights.values() for e in r.scenario.events if isinstance(e, DisturbanceChange)
    ]
    steps = any_flight.scenario.steps
    t0 = min(changes) if changes else (steps[0].time if steps else float(any_flight.t[0]))
    return t0, t0 + TRANSIENT_S


def _window_title(flights: Mapping[str, SimulationResult]) -> str:
    changed = any(isinstance(e, DisturbanceChange) for r in flights.values() for e in r.scenario.events)
    return "first second after the change (transient)" if changed else "first second (transient)"


def _title(case: str, which: int, what: str, flights: Mapping[str, SimulationResult]) -> str:
    head = PAPER_FIGURES[case][which] if case in PAPER_FIGURES else f"{case}: {what}"
    description = next(iter(flights.values())).scenario.description or case
    return f"{head}\n{description}"


def _window_slice(t: Any, window: tuple[float, float] | None) -> slice:
    """The samples a panel shows (all, or those of the window and one step around it),
    so that a zoomed panel does not carry the whole run."""
    if window is None:
        return slice(None)
    lo = max(int(np.searchsorted(t, window[0], side="left")) - 1, 0)
    hi = int(np.searchsorted(t, window[1], side="right")) + 1
    return slice(lo, hi)


def _legend(fig: Any, axes: Any, ncol: int) -> None:
    handles, labels = [], []
    for ax in np.ravel(axes):
        for h, label in zip(*ax.get_legend_handles_labels()):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=8, frameon=False)


def attitude_figure(flights: Mapping[str, SimulationResult], case: str) -> Any:
    """The paper's Fig. 5(a) / Fig. 6: roll, pitch and yaw against the command for every
    controller in ``flights`` (keys ``nominal``, ``baseline``, ``observer``, ``gpr``),
    the whole run (left) and the first second (right). Returns the matplotlib Figure."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), layout="constrained", width_ratios=(2.2, 1), squeeze=False)
    any_flight = next(iter(flights.values()))
    window = _first_window(flights)
    for i in range(3):
        for j, ax in enumerate(axes[i]):
            k = _window_slice(any_flight.t, window if j == 1 else None)
            ax.plot(any_flight.t[k], np.degrees(any_flight.command[k, i]), label=LABELS["command"], **STYLES["command"])
            for name in _ORDER:
                if name in flights:
                    r = flights[name]
                    k = _window_slice(r.t, window if j == 1 else None)
                    ax.plot(r.t[k], np.degrees(r.euler[k, i]), label=LABELS[name], **STYLES[name])
            ax.grid(alpha=0.3)
            if j == 1:
                ax.set_xlim(*window)
                _fit_ylim(ax, window)
        axes[i, 0].set_ylabel(f"{_AXES[i]} (deg)")
    axes[0, 0].set_title("whole run", fontsize=10)
    axes[0, 1].set_title(_window_title(flights), fontsize=10)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.align_ylabels(axes[:, 0])
    fig.suptitle(_title(case, 0, "attitude response", flights), fontsize=11)
    _legend(fig, axes, ncol=3)
    return fig


def estimates_figure(flights: Mapping[str, SimulationResult], case: str) -> Any:
    """The paper's Fig. 5(b) (and its case-2 counterpart): the observer's and the GPR's
    disturbance estimates against the true disturbance, the whole run and the first
    second, and the GPR estimate's error with its ±2σ band (latent standard deviation).
    Returns the matplotlib Figure."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 3, figsize=(13, 7.5), layout="constrained", width_ratios=(2, 1, 1.3), squeeze=False)
    truth = flights["gpr"] if "gpr" in flights else next(iter(flights.values()))
    window = _first_window(flights)
    for i in range(3):
        for j, ax in enumerate(axes[i, :2]):
            k = _window_slice(truth.t, window if j == 1 else None)
            ax.plot(truth.t[k], np.degrees(truth.disturbance[k, i]), label=LABELS["truth"], **STYLES["truth"])
            for name in ("gpr", "observer", "observer_fast", "hybrid", "online"):
                if name in flights:
                    r = flights[name]
                    k = _window_slice(r.t, window if j == 1 else None)
                    label = LABELS["gpr_estimate" if name == "gpr" else name]
                    ax.plot(r.t[k], np.degrees(r.estimate[k, i]), label=label, **STYLES[name])
            ax.grid(alpha=0.3)
            if j == 1:
                ax.set_xlim(*window)
                _fit_ylim(ax, window)
        axes[i, 0].set_ylabel(f"{_DISTURBANCES[i]} (deg/s²)")
        ax = axes[i, 2]
        if "gpr" in flights:
            r = flights["gpr"]
            err = np.degrees(r.estimate[:, i] - r.disturbance[:, i])
            two_sd = 2.0 * np.degrees(np.sqrt(r.estimate_variance[:, i]))
            ax.fill_between(r.t, -two_sd, two_sd, label=LABELS["band"], **STYLES["band"])
            ax.plot(r.t, err, label=LABELS["error"], **STYLES["error"])
            ax.axhline(0.0, color="0.2", lw=0.8, zorder=0)
            band = float(np.max(two_sd))
            top = float(max(np.max(np.abs(err)), band, 1e-300))
            if band > 0 and top > 20 * band:
                # Errors far beyond the band (case 2's transients): linear up to the
                # power of ten above 1.5 × the band, logarithmic beyond, so that both show.
                linthresh = 10.0 ** math.ceil(math.log10(1.5 * band))
                ax.set_yscale("symlog", linthresh=linthresh, linscale=1.5)
                ax.set_ylim(-1.5 * top, 1.5 * top)
            else:
                ax.set_ylim(-1.15 * top, 1.15 * top)
        ax.set_ylabel("GPR error (deg/s²)")
        ax.grid(alpha=0.3)
    axes[0, 0].set_title("whole run", fontsize=10)
    axes[0, 1].set_title(_window_title(flights), fontsize=10)
    axes[0, 2].set_title("GPR error and its ±2σ band", fontsize=10)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.align_ylabels(axes[:, 0])
    fig.suptitle(_title(case, 1, "disturbance estimates", flights), fontsize=11)
    _legend(fig, axes, ncol=3)
    return fig


def _fit_ylim(ax: Any, window: tuple[float, float]) -> None:
    """Y limits of a zoomed panel from the data inside its time window."""
    lo, hi = np.inf, -np.inf
    for line in ax.get_lines():
        x, y = np.asarray(line.get_xdata(), dtype=float), np.asarray(line.get_ydata(), dtype=float)
        inside = (x >= window[0]) & (x <= window[1])
        if inside.any():
            lo, hi = min(lo, float(y[inside].min())), max(hi, float(y[inside].max()))
    if np.isfinite(lo) and np.isfinite(hi):
        pad = 0.06 * (hi - lo) if hi > lo else max(1.0, abs(hi)) * 0.1
        ax.set_ylim(lo - pad, hi + pad)


def plot_case(
    flights: Mapping[str, SimulationResult],
    attitude_path: str | os.PathLike[str],
    estimates_path: str | os.PathLike[str],
    case: str,
) -> tuple[Path, Path]:
    """Write :func:`attitude_figure` and :func:`estimates_figure` of one case."""
    figure_format(attitude_path, "attitude_path")
    figure_format(estimates_path, "estimates_path")
    attitude = save_figure(attitude_figure(flights, case), attitude_path)
    return attitude, save_figure(estimates_figure(flights, case), estimates_path)


def flight_figure(result: SimulationResult, label: str = "response") -> Any:
    """Roll, pitch and yaw of one flight against their commands (deg); ``label`` says
    what flew (the legend entry). Returns the matplotlib Figure."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7.5, 6.5), layout="constrained", squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(result.t, np.degrees(result.command[:, i]), label=LABELS["command"], **STYLES["command"])
        ax.plot(result.t, np.degrees(result.euler[:, i]), label=label, **STYLES["response"])
        ax.set_ylabel(f"{_AXES[i]} (deg)")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    scenario = result.scenario
    fig.suptitle(f"{scenario.name}: attitude, {label}\n{scenario.description or ''}".rstrip(), fontsize=11)
    _legend(fig, axes, ncol=2)
    return fig


def plot_attitude(result: SimulationResult, path: str | os.PathLike[str], label: str = "response") -> Path:
    """Write :func:`flight_figure` to ``path`` (``.png``, ``.pdf`` or ``.svg``), atomically."""
    figure_format(path)
    return save_figure(flight_figure(result, label), path)
