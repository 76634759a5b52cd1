"""Closed-loop simulation: :func:`simulate` flies a :class:`~uamgpr.sim.scenario.Scenario`
inside the Rust core with the interpreter released and returns a
:class:`SimulationResult` of numpy arrays (one (n, k) block from the core, each field a
view of its columns)."""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .. import _core
from .._io import atomic_write
from ..validation import check_type
from .conditions import StepCommand
from .scenario import Scenario

__all__ = ["DEFAULT_MAX_SAMPLES", "SimulationResult", "flight_arguments", "simulate", "simulate_raw"]

FloatArray = npt.NDArray[np.float64]

#: Default bound on the samples (control steps) of one flight; raise it with
#: ``simulate(..., max_samples=...)``.
DEFAULT_MAX_SAMPLES: int = _core.DEFAULT_MAX_SAMPLES

_FIELDS = (
    "t", "euler", "rates", "velocity", "position", "command", "rate_command",
    "moment_command", "throttle", "unallocated", "disturbance", "estimate", "estimate_variance",
    "wind", "measured_euler", "measured_rates",
)  # fmt: skip


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Time histories of one flight, one row per control step (sampled at its start).

    ``t`` (n,) s; ``euler``, ``command`` (n, 3) rad, the true attitude; ``rates`` (n, 3)
    rad/s, true; ``velocity`` (n, 3) m/s body; ``position`` (n, 3) m NED;
    ``rate_command`` (n, 3); ``moment_command`` (n, 3) N·m; ``throttle`` (n, 8) commanded
    rotor throttles (column k − 1 is rotor k, rotors numbered 1..8); ``unallocated`` (n, 4) wrench [ΣF_z, L, M, N] the rotors could not
    produce; ``disturbance`` (n, 3) the true lumped disturbance on the rate dynamics as
    the autopilot's model sees it, rad/s²; ``estimate`` and ``estimate_variance`` (n, 3)
    the estimator's; ``wind`` (n, 3) the wind at the vehicle, NED m/s;
    ``measured_euler`` and ``measured_rates`` (n, 3) what the flight computer measured;
    ``event_times`` the times of the scenario's events (s); ``estimator`` which estimator
    flew (``Estimator.kind``: "observer", "gpr", …; "none" without compensation);
    ``learning`` what an in-flight learner (``online``, ``online_indi``) did over the
    flight, the points its windows ``inserted``, ``removed`` (to make room), ``refused``
    and ``forgotten`` (for their age) on each axis (p, q, r), None for an estimator that
    does not learn.
    """

    scenario: Scenario
    t: FloatArray
    euler: FloatArray
    rates: FloatArray
    velocity: FloatArray
    position: FloatArray
    command: FloatArray
    rate_command: FloatArray
    moment_command: FloatArray
    throttle: FloatArray
    unallocated: FloatArray
    disturbance: FloatArray
    estimate: FloatArray
    estimate_variance: FloatArray
    wind: FloatArray
    measured_euler: FloatArray
    measured_rates: FloatArray
    estimator: str = "none"
    learning: dict[str, tuple[int, int, int]] | None = None

    @property
    def event_times(self) -> FloatArray:
        """Times of the scenario's events (s)."""
        return np.array([e.time for e in self.scenario.events], dtype=np.float64)

    def arrays(self) -> dict[str, FloatArray]:
        """The time histories by name."""
        return {name: getattr(self, name) for name in _FIELDS}

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the arrays (and the scenario as TOML, and which estimator flew) to a
        ``.npz`` file, atomically."""

        def write(f: Any) -> None:
            buf = io.BytesIO()
            payload: dict[str, Any] = {
                "scenario": np.array(self.scenario.name),
                "scenario_toml": np.array(self.scenario.to_toml()),
                "estimator": np.array(self.estimator),
                "event_times": self.event_times,
                # rows inserted, removed, refused, forgotten; columns p, q, r (absent: no learner)
                **({} if self.learning is None else {"learning": np.array(
                    [self.learning[k] for k in ("inserted", "removed", "refused", "forgotten")], dtype=np.int64)}),
                **self.arrays(),
            }
            np.savez(buf, **payload)
            f.write(buf.getvalue())

        return atomic_write(path, write)

    def save_ulog(self, path: str | os.PathLike[str]) -> Path:
        """Write the flight as a PX4 ULog file (``.ulg``: Flight Review, PlotJuggler,
        pyulog), atomically; the topics are in :mod:`uamgpr.sim.ulog`."""
        from .ulog import save_ulog

        return save_ulog(self, path)


def simulate(
    scenario: Scenario, estimator: _core.Estimator | None = None, *, max_samples: int = DEFAULT_MAX_SAMPLES
) -> SimulationResult:
    """Fly ``scenario`` in closed loop (plant, sensors, autopilot, allocation) inside Rust,
    with ``estimator`` compensating the disturbance in the inner loop (none by default).
    A flight of more than ``max_samples`` control steps is refused before anything is
    allocated; a diverging flight raises :class:`uamgpr.DivergenceError` saying when."""
    raw = simulate_raw(scenario, estimator, max_samples)
    # One (n, k) block from the core; each field is a view of its columns.
    data = raw["data"]
    arrays = {
        name: data[:, start] if width == 1 else data[:, start : start + width]
        for name, (start, width) in raw["layout"].items()
    }
    learning = raw["learning"]
    return SimulationResult(
        scenario=scenario, **arrays, estimator="none" if estimator is None else estimator.kind,
        learning=None if learning is None else {k: (int(v[0]), int(v[1]), int(v[2])) for k, v in learning.items()},
    )  # fmt: skip


def simulate_raw(
    scenario: Scenario, estimator: _core.Estimator | None, max_samples: int, reduce: dict[str, Any] | None = None
) -> dict[str, Any]:
    """What the core returns for a flight: ``data`` (n, k) and ``layout`` (name → start,
    width); with ``reduce``, ``reduced``, the sums the core kept while flying instead of
    the histories (see :func:`uamgpr.campaign.run.reduction`); and ``learning``, what an
    in-flight learner's windows did (None for an estimator that does not learn)."""
    return _core.simulate(**flight_arguments(scenario, estimator), max_samples=max_samples, reduce=reduce)


def flight_arguments(scenario: Scenario, estimator: _core.Estimator | None) -> dict[str, Any]:
    """The core's arguments for a flight of ``scenario`` with ``estimator``, as
    ``_core.simulate`` and ``_core.FlightStepper`` take them (checked types)."""
    check_type("scenario", scenario, Scenario)
    if estimator is not None:
        check_type("estimator", estimator, _core.Estimator)
    steps: Sequence[StepCommand] = scenario.steps
    times = np.array([s.time for s in steps], dtype=np.float64)
    euler = np.array([[s.roll, s.pitch, s.yaw] for s in steps], dtype=np.float64).reshape(-1, 3)
    return dict(
        plant=scenario.plant,
        autopilot=scenario.autopilot(),
        disturbance=scenario.disturbance.rate,
        command_times=times,
        command_euler=euler,
        duration=scenario.duration,
        dt=1.0 / scenario.rate_hz,
        substeps=scenario.substeps,
        plant_failed_rotors=list(scenario.failed_rotors),
        estimator=estimator,
        cg_offset=scenario.cg_offset,
        aero=None if scenario.aero is None else scenario.aero._native,
        wind=None if scenario.wind is None else scenario.wind._native,
        gusts=[g._native for g in scenario.gusts],
        turbulence=None if scenario.turbulence is None else scenario.turbulence._native,
        sensors=None if scenario.sensors is None else scenario.sensors._native,
        events=[e._native for e in scenario.events],
    )
