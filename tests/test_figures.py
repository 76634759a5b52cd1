"""The figures through matplotlib's objects: titles naming the paper figure, axis labels,
legend entries, the paper's conventions (observer green dashed), and every plotted line
visible: no line fully covered by another over the visible x-range."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

pytest.importorskip("matplotlib")
import matplotlib  # noqa: E402

matplotlib.use("Agg")
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from uamgpr import plotting  # noqa: E402
from uamgpr.reproduce import CaseResult, run_case  # noqa: E402


@pytest.fixture(scope="module")
def cases() -> dict[str, CaseResult]:
    # The paper's four controllers: the figures of Fig. 5 and 6 as the paper draws them.
    paper = ("nominal", "baseline", "observer", "gpr")
    return {case: run_case(case, controllers=paper) for case in ("case1", "case2_plus30")}


def test_new_controllers_are_drawn_and_labelled(close_figures: None) -> None:
    flights = run_case("disturbance_change").flights
    fig = plotting.attitude_figure(flights, "disturbance_change")
    labels = legend_texts(fig)
    for name in ("observer_fast", "hybrid", "online"):
        assert plotting.LABELS[name] in labels
    assert fig.axes[1].get_title() == "first second after the change (transient)"
    assert fig.axes[1].get_xlim() == (5.0, 6.0)
    est = plotting.estimates_figure(flights, "disturbance_change")
    assert {plotting.LABELS[n] for n in ("observer_fast", "hybrid", "online")} <= set(legend_texts(est))


@pytest.fixture()
def close_figures() -> Iterator[None]:
    import matplotlib.pyplot as plt

    yield
    plt.close("all")


# ---------------------------------------------------------------- visibility


def _style(line: Line2D) -> tuple[Any, ...]:
    return (to_rgba(line.get_color(), line.get_alpha()), line.get_linestyle(), round(float(line.get_linewidth()), 3))


def _shows_through(lower: Line2D, upper: Line2D) -> bool:
    """Whether ``lower`` still shows where ``upper`` is drawn on top of the same data:
    ``upper`` has gaps (dashed or dotted), or ``lower`` is clearly wider."""
    return upper.get_linestyle() not in ("-", "solid") or lower.get_linewidth() >= upper.get_linewidth() + 1.0


def hidden_lines(fig: Figure) -> list[str]:
    """Lines fully covered by another: for every pair of lines in an axes whose data
    coincide (within 0.5 % of the axes' height) over the visible x-range, identical style
    is an error, and the one drawn first must show through the one drawn over it."""
    problems = []
    for ax in fig.axes:
        lo, hi = ax.get_xlim()
        y0, y1 = ax.get_ylim()
        tol = 0.005 * abs(y1 - y0)
        lines = [ln for ln in ax.get_lines() if ln.get_visible() and len(ln.get_xdata()) > 1]
        # Drawing order: by z-order, then by the order they were added.
        order = sorted(range(len(lines)), key=lambda k: (lines[k].get_zorder(), k))
        for a_pos, a in enumerate(order):
            for b in order[a_pos + 1 :]:
                lower, upper = lines[a], lines[b]
                xl, yl = (np.asarray(v, dtype=float) for v in lower.get_data())
                xu, yu = (np.asarray(v, dtype=float) for v in upper.get_data())
                inside = (xl >= lo) & (xl <= hi)
                if not inside.any() or xu.shape != xl.shape or not np.array_equal(xu, xl):
                    continue
                if ax.get_yscale() != "linear":
                    same = np.allclose(yl[inside], yu[inside], rtol=1e-3, atol=0.0)
                else:
                    same = bool(np.max(np.abs(yl[inside] - yu[inside])) <= tol)
                if not same:
                    continue
                name = f"{ax.get_title() or ax.get_ylabel()}: {lower.get_label()!r} under {upper.get_label()!r}"
                if _style(lower) == _style(upper):
                    problems.append(f"{name}: same style, same data")
                elif not _shows_through(lower, upper):
                    problems.append(f"{name}: covered")
    return problems


def test_the_visibility_check_can_fail(close_figures: None) -> None:
    """The check itself: two solid lines of the same width on the same data are caught,
    a wide line under a thin one or a dashed one over a solid one is not."""
    fig = Figure()
    ax = fig.add_subplot()
    t = np.linspace(0, 1, 50)
    ax.plot(t, t, color="k", lw=1.5, label="a")
    ax.plot(t, t, color="r", lw=1.5, label="b")
    assert hidden_lines(fig) == [": 'a' under 'b': covered"]
    fig = Figure()
    ax = fig.add_subplot()
    ax.plot(t, t, color="0.7", lw=4.5, label="wide")
    ax.plot(t, t, color="b", lw=1.5, label="thin")
    ax.plot(t, t, color="g", ls="--", lw=1.5, label="dashed")
    assert hidden_lines(fig) == []
    fig = Figure()
    ax = fig.add_subplot()
    ax.plot(t, t, color="g", ls="--", label="same")
    ax.plot(t, t, color="g", ls="--", label="same again")
    assert hidden_lines(fig) == [": 'same' under 'same again': same style, same data"]


# ---------------------------------------------------------------- the paper's figures


def legend_texts(fig: Figure) -> list[str]:
    return [t.get_text() for legend in fig.legends for t in legend.get_texts()]


def by_label(ax: Any, label: str) -> Line2D:
    found = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(found) == 1, (label, [ln.get_label() for ln in ax.get_lines()])
    return found[0]


@pytest.mark.parametrize(("case", "paper"), [("case1", "Paper Fig. 5(a)"), ("case2_plus30", "Paper Fig. 6")])
def test_attitude_figure(cases: dict[str, CaseResult], close_figures: None, case: str, paper: str) -> None:
    fig = plotting.attitude_figure(cases[case].flights, case)
    title = fig.get_suptitle()
    assert title.startswith(f"{paper}: attitude response") and "d = (50, 50, 0) deg/s²" in title
    assert to_rgba(fig._suptitle.get_color()) == to_rgba("black")
    axes = np.array(fig.axes).reshape(3, 2)
    assert [ax.get_ylabel() for ax in axes[:, 0]] == ["roll φ (deg)", "pitch θ (deg)", "yaw ψ (deg)"]
    assert all(ax.get_xlabel() == "time (s)" for ax in axes[-1])
    assert axes[0, 0].get_title() == "whole run" and axes[0, 1].get_title() == "first second (transient)"
    # The transient panel shows the first second after the first step, on a scale of its own.
    assert all(ax.get_xlim() == (0.0, 1.0) for ax in axes[:, 1])
    assert legend_texts(fig) == [
        "command",
        "nominal (disturbance-free, no compensation)",
        "baseline (disturbance, no compensation)",
        "nonlinear disturbance observer (Chen 2004)",
        "GPR compensation",
    ]
    # The paper: the observer is the green dashed line.
    observer = by_label(axes[0, 0], "nonlinear disturbance observer (Chen 2004)")
    assert observer.get_linestyle() == "--" and to_rgba(observer.get_color()) == to_rgba("tab:green")
    # Case 1's nominal, observer and GPR responses coincide at steady state: all show.
    assert hidden_lines(fig) == []


@pytest.mark.parametrize(("case", "paper"), [("case1", "Paper Fig. 5(b)"), ("case2_plus30", "paper Fig. 6")])
def test_estimates_figure(cases: dict[str, CaseResult], close_figures: None, case: str, paper: str) -> None:
    fig = plotting.estimates_figure(cases[case].flights, case)
    assert paper in fig.get_suptitle().splitlines()[0]
    axes = np.array(fig.axes).reshape(3, 3)
    assert [ax.get_ylabel() for ax in axes[:, 0]] == ["$d_p$ (deg/s²)", "$d_q$ (deg/s²)", "$d_r$ (deg/s²)"]
    assert all(ax.get_ylabel() == "GPR error (deg/s²)" for ax in axes[:, 2])
    assert all(ax.get_xlabel() == "time (s)" for ax in axes[-1])
    assert set(legend_texts(fig)) == {
        "true disturbance (as the autopilot's model sees it)",
        "GPR estimate (posterior mean)",
        "nonlinear disturbance observer (Chen 2004)",
        "GPR ±2σ (latent standard deviation)",
        "GPR estimate − true disturbance",
    }
    # The GPR estimate lies on the true disturbance in case 1: the truth shows around it.
    assert hidden_lines(fig) == []
    # The ±2σ band is visible in its panel: at least 5 % of the panel's height
    # (in display units, so that a symlog scale counts as drawn).
    for ax in axes[:, 2]:
        (band,) = ax.collections
        assert band.get_alpha() and band.get_alpha() >= 0.2
        extents = band.get_paths()[0].vertices[:, 1]
        top, bottom = ax.transData.transform([[0, extents.max()], [0, extents.min()]])[:, 1]
        y0, y1 = ax.transAxes.transform([[0, 0], [0, 1]])[:, 1]
        assert (top - bottom) >= 0.05 * (y1 - y0), ax.get_ylabel()


def test_flight_figure_says_what_flew(cases: dict[str, CaseResult], close_figures: None) -> None:
    result = cases["case1"].flights["observer"]
    fig = plotting.flight_figure(result, label="nonlinear disturbance observer (Chen 2004)")
    assert fig.get_suptitle().startswith("case1: attitude, nonlinear disturbance observer (Chen 2004)")
    assert legend_texts(fig) == ["command", "nonlinear disturbance observer (Chen 2004)"]
    assert [ax.get_ylabel() for ax in fig.axes] == ["roll φ (deg)", "pitch θ (deg)", "yaw ψ (deg)"]
    assert hidden_lines(fig) == []


def test_figure_suffixes(tmp_path: Any) -> None:
    from uamgpr.errors import ParameterError

    assert plotting.figure_format(tmp_path / "a.PDF") == "pdf"
    with pytest.raises(ParameterError, match=r"^--plot must end in \.png, \.pdf, \.svg"):
        plotting.figure_format(tmp_path / "a.jpg", "--plot")
