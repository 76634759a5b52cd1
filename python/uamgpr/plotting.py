"""Re-exports, for scripts that import ``uamgpr.plotting``: the module is now
:mod:`uamgpr.study.plotting`."""

from __future__ import annotations

from .study.plotting import (
    FIGURE_FORMATS,
    LABELS,
    PAPER_FIGURES,
    STYLES,
    attitude_figure,
    estimates_figure,
    figure_format,
    flight_figure,
    plot_attitude,
    plot_case,
    save_figure,
)

__all__ = [
    "FIGURE_FORMATS",
    "LABELS",
    "PAPER_FIGURES",
    "STYLES",
    "attitude_figure",
    "estimates_figure",
    "figure_format",
    "flight_figure",
    "plot_attitude",
    "plot_case",
    "save_figure",
]
