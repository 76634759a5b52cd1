"""A flight's HTML report (issue 21): Flight Review's plot set for one of our flights, in one
self-contained file (bokeh, its JavaScript inline: no network), zoomable, with the time
axes linked.

Panels, top to bottom: roll, pitch and yaw against the command, with the disturbance-free
flight of the same commands underneath when given; body rates against the rate command;
the eight rotors' throttle commands with saturation (0 and 1) marked; the disturbance
estimate with its ±2σ band against the true lumped disturbance (for a flight with an
estimator); the wind; the measured gyro's spectrum (Welch's averaged periodogram, Hann
windows of 1 s). The scenario's events (rotor faults, payload changes, disturbance changes)
are marked on every time panel. Angles in deg, rates in deg/s, the disturbance in deg/s².
"""

from __future__ import annotations

import html
import os
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from .._io import atomic_write
from ..errors import ParameterError

if TYPE_CHECKING:
    from .flight import SimulationResult

__all__ = ["COLOURS", "flight_report_html", "gyro_psd", "save_flight_report"]

#: One colour per axis and per rotor (bokeh's Category10), the same in every panel.
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f")
_AXES = ("roll", "pitch", "yaw")


def gyro_psd(rates: Any, dt: float, segment_s: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Welch's estimate of the one-sided power spectral density of each column of
    ``rates`` (n, 3) sampled every ``dt`` s: Hann windows of ``segment_s`` (at most the
    whole record), half overlapping, averaged. Returns (frequencies in Hz, PSD (m, 3) in
    units²/Hz)."""
    x = np.asarray(rates, dtype=np.float64)
    n = min(len(x), max(8, int(round(segment_s / dt))))
    step = max(1, n // 2)
    window = np.hanning(n)
    scale = 1.0 / (np.sum(window**2) / dt)
    segments = [x[i : i + n] for i in range(0, len(x) - n + 1, step)]
    spectra = [np.abs(np.fft.rfft((s - s.mean(axis=0)) * window[:, None], axis=0)) ** 2 for s in segments]
    psd = np.mean(spectra, axis=0) * scale
    psd[1:-1] *= 2.0  # one-sided
    return np.fft.rfftfreq(n, dt), psd


def flight_report_html(result: SimulationResult, nominal: SimulationResult | None = None, title: str = "") -> str:
    """The report of ``result`` (module docs) as one HTML document; ``nominal`` the
    disturbance-free flight drawn underneath the attitude."""
    from bokeh.embed import file_html
    from bokeh.layouts import column
    from bokeh.models import ColumnDataSource
    from bokeh.models.annotations import Band, Span
    from bokeh.plotting import figure
    from bokeh.resources import INLINE

    if len(result.t) == 0:
        raise ParameterError("result", "has no samples: a flight report needs at least one")
    if nominal is not None and len(nominal.t) != len(result.t):
        raise ParameterError("nominal", f"has {len(nominal.t)} samples, the flight {len(result.t)}: not the same commands")
    t = np.asarray(result.t)
    deg = np.degrees
    tools = "xpan,xwheel_zoom,box_zoom,reset,hover,save"
    panels: list[Any] = []

    def panel(name: str, unit: str, height: int = 220) -> Any:
        shared = {"x_range": panels[0].x_range} if panels else {}  # the time axes linked
        p = figure(title=name, height=height, sizing_mode="stretch_width", tools=tools, x_axis_label="time (s)",
                   y_axis_label=unit, **shared)  # fmt: skip
        for e in result.scenario.events:
            p.add_layout(Span(location=e.time, dimension="height", line_color="#555555", line_dash="dashed"))
        panels.append(p)
        return p

    for i, axis in enumerate(_AXES):
        p = panel(f"{axis}: attitude and command", "deg")
        if nominal is not None:
            p.line(t, deg(nominal.euler[:, i]), color="#bbbbbb", line_width=3, legend_label="disturbance-free flight")
        p.line(t, deg(result.command[:, i]), color="#000000", line_dash="dashed", legend_label="command")
        p.line(t, deg(result.euler[:, i]), color=COLOURS[i], legend_label=axis)
    p = panel("body rates and rate command", "deg/s")
    for i, axis in enumerate(_AXES):
        p.line(t, deg(result.rates[:, i]), color=COLOURS[i], legend_label=f"{axis} rate")
        p.line(t, deg(result.rate_command[:, i]), color=COLOURS[i], line_dash="dashed", legend_label=f"{axis} rate command")
    p = panel("throttle commands (saturation at 0 and 1 marked)", "throttle")
    for level in (0.0, 1.0):
        p.add_layout(Span(location=level, dimension="width", line_color="#d62728", line_width=2))
    for k in range(result.throttle.shape[1]):
        p.line(t, result.throttle[:, k], color=COLOURS[k % len(COLOURS)], legend_label=f"rotor {k + 1}")
    if result.estimator != "none":
        for i, axis in enumerate(_AXES):
            p = panel(f"{axis}: disturbance estimate ±2σ ({result.estimator}) and the true disturbance", "deg/s²")
            mean = deg(result.estimate[:, i])
            sigma = deg(np.sqrt(np.maximum(result.estimate_variance[:, i], 0.0)))
            band = ColumnDataSource({"t": t, "lower": mean - 2 * sigma, "upper": mean + 2 * sigma})
            p.add_layout(Band(base="t", lower="lower", upper="upper", source=band, fill_alpha=0.25,
                              fill_color=COLOURS[i], line_color=None))  # fmt: skip
            p.line(t, deg(result.disturbance[:, i]), color="#000000", legend_label="true lumped disturbance")
            p.line(t, mean, color=COLOURS[i], legend_label="estimate")
    p = panel("wind at the vehicle (NED)", "m/s")
    for i, name in enumerate(("north", "east", "down")):
        p.line(t, result.wind[:, i], color=COLOURS[i], legend_label=name)
    freq, psd = gyro_psd(np.degrees(result.measured_rates), float(t[1] - t[0]) if len(t) > 1 else 1.0)
    spectrum = figure(title="measured gyro: power spectral density (Welch, 1 s Hann windows)", height=260,
                      sizing_mode="stretch_width", tools="pan,wheel_zoom,box_zoom,reset,hover,save", y_axis_type="log",
                      x_axis_label="frequency (Hz)", y_axis_label="(deg/s)²/Hz")  # fmt: skip
    for i, axis in enumerate(_AXES):
        spectrum.line(freq[1:], np.maximum(psd[1:, i], 1e-30), color=COLOURS[i], legend_label=axis)
    panels.append(spectrum)
    for p in panels:
        p.legend.click_policy = "hide"  # a click on a legend entry hides its line
        p.add_layout(p.legend[0], "right")  # beside the plot, not over the data
    heading = title or f"{result.scenario.name} flown with {result.estimator}"
    return file_html(column(*panels, sizing_mode="stretch_width"), INLINE, html.escape(heading))


def save_flight_report(result: SimulationResult, path: str | os.PathLike[str],
                       nominal: SimulationResult | None = None) -> Path:  # fmt: skip
    """Write :func:`flight_report_html` of ``result`` to ``path`` atomically."""
    data = flight_report_html(result, nominal).encode("utf-8")

    def write(f: IO[bytes]) -> None:
        f.write(data)

    return atomic_write(path, write)
