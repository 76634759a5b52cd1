"""The structure-aware GP's identification flight (issue 18): flown in the scenario's
steady conditions, without what happens at one moment of one flight, so that the hybrids
learn the disturbance that follows the state (rotor aerodynamics in a wind, a CG offset)
and nothing of the flight they will be compared in."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uamgpr import scenarios
from uamgpr.learn.data import paper_dataset
from uamgpr.learn.features import STRUCTURE_FEATURES
from uamgpr.learn.training import IDENTIFICATION_TURBULENCE_SEED, identification_scenario
from uamgpr.study.survey import survey_scenario

STEADY = ("vehicle", "gains", "disturbance", "rate_hz", "substeps", "allocation", "failed_rotors", "cg_offset",
          "aero", "wind")  # fmt: skip


@pytest.mark.parametrize("name", scenarios.names())
def test_it_keeps_the_steady_conditions_and_drops_the_moments(name: str) -> None:
    sc = survey_scenario(name, seed=3)
    flight = identification_scenario(sc)
    for field in STEADY:
        assert getattr(flight, field) == getattr(sc, field), field
    assert flight.gusts == () and flight.events == () and flight.sensors is None
    if sc.turbulence is None:
        assert flight.turbulence is None
    else:  # the same kind of turbulence, another realisation of it
        assert flight.turbulence == dataclasses.replace(
            sc.turbulence, seed=sc.turbulence.seed + IDENTIFICATION_TURBULENCE_SEED
        )


def test_in_a_wind_it_sees_the_rotor_aerodynamics_the_old_flight_did_not() -> None:
    # wind_steps_repeated: a steady 10 m/s wind through rotors with aerodynamics, and no
    # constant disturbance. The training flight of before (the scenario's constant
    # disturbance only) saw a lumped disturbance of zero up to the differencing error; the
    # identification flight sees the drag and flapping moments of the wind: its roll and
    # pitch targets are larger by orders of magnitude (RMS 1e-5 against 0.5-2.6 rad/s² here).
    sc = scenarios.get("wind_steps_repeated")
    assert sc.disturbance.rate == (0.0, 0.0, 0.0) and sc.aero is not None and sc.wind is not None
    common = dict(n_points=150, seed=0, features=STRUCTURE_FEATURES, control_rate_hz=sc.rate_hz, settle=0.0)
    before = paper_dataset(sc.disturbance, **common)  # type: ignore[arg-type]
    now = paper_dataset(sc.disturbance, scenario=identification_scenario(sc), **common)  # type: ignore[arg-type]
    for axis in ("roll", "pitch"):
        quiet = float(np.sqrt(np.mean(before[axis].y ** 2)))
        windy = float(np.sqrt(np.mean(now[axis].y ** 2)))
        assert windy > 1000.0 * quiet, (axis, quiet, windy)
