"""One colour per controller across every figure the project draws (issue 22, item 7): the
registry's (uamgpr.learn.controllers.controller_colour) in the paper's figures, the survey's
and the campaign report's PNG figures and HTML page, each controller its own; and the
campaign figures' axes in words with units."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("matplotlib")
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402

import uamgpr  # noqa: E402
from uamgpr import plotting  # noqa: E402
from uamgpr.campaign import Campaign, load_table  # noqa: E402
from uamgpr.campaign import report as campaign_report  # noqa: E402
from uamgpr.learn.controllers import CONTROLLERS, REGISTRY, controller_colour  # noqa: E402
from uamgpr.reproduce import run_case  # noqa: E402
from uamgpr.study import plotting as study_plotting  # noqa: E402
from uamgpr.study import survey  # noqa: E402


@pytest.fixture()
def captured(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[Any]]:
    """The figures the code under test saves, kept open instead of written."""
    figures: list[Any] = []
    yield figures
    plt.close("all")


def test_every_controller_has_its_own_colour() -> None:
    colours = [REGISTRY[c].colour for c in CONTROLLERS]
    assert len(set(colours)) == len(colours), colours
    assert all(to_hex(c) == c for c in colours)  # valid for matplotlib and bokeh alike
    assert controller_colour("observer_tuned") == controller_colour("observer")


def test_the_paper_figures_draw_each_controller_in_its_colour() -> None:
    flights = run_case("disturbance_change").flights
    fig = plotting.attitude_figure(flights, "disturbance_change")
    by_label = {v: k for k, v in plotting.LABELS.items()}
    drawn = 0
    for ax in fig.axes:
        for line in ax.get_lines():
            name = by_label.get(str(line.get_label()))
            if name in REGISTRY:
                assert to_hex(line.get_color()) == controller_colour(name), name
                drawn += 1
    assert drawn >= 6
    plt.close(fig)


def test_the_survey_figure_draws_each_controller_in_its_colour(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, captured: list[Any]
) -> None:
    monkeypatch.setattr(study_plotting, "save_figure", lambda fig, path: captured.append(fig))
    job = {
        "controllers": {c: {"rmse_deg": 1.0 + k, "activity_per_s": 1.0 + k, "lost": None}
                        for k, c in enumerate(survey.SURVEY_CONTROLLERS)},
        "best_classical": {"rmse_deg": 2.0},
        "budget_per_s": 3.0,
    }  # fmt: skip
    survey._figure(tmp_path / "f.png", "case", [job])
    (fig,) = captured
    scatter = fig.axes[1]  # the legend's axes: one collection per controller, in order
    for c, points in zip(survey.SURVEY_CONTROLLERS, scatter.collections):
        assert points.get_label() == c
        assert to_hex(points.get_edgecolor()[0]) == controller_colour(c), c
    # baseline and truth no longer share a colour (they did: C0 and C10 % 10).
    assert controller_colour("baseline") != controller_colour("truth")


def test_the_campaign_figures_use_the_registry_and_label_their_axes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, captured: list[Any]
) -> None:
    uamgpr.scenarios.get("case1").with_(duration=1.0).save_toml(tmp_path / "base.toml")
    spec = tmp_path / "spec.toml"
    spec.write_text(
        'name = "colours"\nruns = 4\nseed = 1\nscenario = "base.toml"\ncontrollers = ["baseline", "observer", "indi"]\n'
        '[report]\nmetric = "roll.peak_error_deg"\n'
        '[[dispersions]]\npath = "disturbance.rate[0]"\ndist = "uniform"\nlow = 0.7\nhigh = 1.0\n'
    )
    campaign = Campaign.from_toml(spec)
    campaign.run(tmp_path / "mc")
    monkeypatch.setattr(campaign_report, "_save_figure", lambda fig, path: captured.append(fig))
    campaign_report._figures(load_table(tmp_path / "mc"), campaign, tmp_path)
    assert captured
    for fig in captured:
        for ax in fig.axes:
            for line in ax.get_lines():
                assert to_hex(line.get_color()) == controller_colour(str(line.get_label()))
            for points in ax.collections:
                assert to_hex(points.get_facecolor()[0]) == controller_colour(str(points.get_label()))
    ecdf = captured[0].axes[0]  # the first metric, steady-state error, in words with its unit
    assert ecdf.get_xlabel() == "roll steady-state error (deg)"
    scatter = captured[-1].axes[0]
    assert scatter.get_xlabel() == "disturbance.rate[0] (rad/s²)"
    assert scatter.get_ylabel() == "roll peak error (deg)"
    assert np.isfinite([ln.get_xdata()[0] for ln in ecdf.get_lines()]).all()
