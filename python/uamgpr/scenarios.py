"""The paper's scenarios (section 4), named so that users can list, run and vary them.

Each is a :class:`~uamgpr.simulation.Scenario`; vary one with ``scenario.with_(...)``.
"""

from __future__ import annotations

from collections.abc import Callable

from .errors import ParameterError
from .simulation import Disturbance, Scenario, StepCommand

__all__ = ["CASE1_DISTURBANCE_DEG", "CASE2_STEPS", "get", "names"]

#: The paper's case-1 disturbance on (ṗ, q̇, ṙ), deg/s².
CASE1_DISTURBANCE_DEG = (50.0, 50.0, 0.0)

#: Case 2's sequence of step commands (the paper shows several steps without listing
#: them): roll and pitch of both signs up to 20 deg, then a 10 deg yaw step, 5 s apart.
CASE2_STEPS = (
    StepCommand.degrees(0.0, 10.0, 10.0, 0.0),
    StepCommand.degrees(5.0, 20.0, -10.0, 0.0),
    StepCommand.degrees(10.0, -20.0, 20.0, 0.0),
    StepCommand.degrees(15.0, -10.0, -20.0, 0.0),
    StepCommand.degrees(20.0, 0.0, 0.0, 10.0),
)
_CASE2_DURATION = 25.0
_CASE1_STEP = (StepCommand.degrees(0.0, 10.0, 10.0, 0.0),)


def _case1() -> Scenario:
    return Scenario(
        name="case1",
        description="Case 1: d = (50, 50, 0) deg/s², step (10, 10, 0) deg, 10 s",
        steps=_CASE1_STEP,
        disturbance=Disturbance.constant_deg(*CASE1_DISTURBANCE_DEG),
    )


def _case1_nominal() -> Scenario:
    return _case1().with_(
        name="case1_nominal", description="Case 1 without disturbance", disturbance=Disturbance.none()
    )


def _case2(error: float) -> Callable[[], Scenario]:
    tag = "plus30" if error > 0 else "minus30"

    def make() -> Scenario:
        return Scenario(
            name=f"case2_{tag}",
            description=f"Case 2: d = (50, 50, 0) deg/s², plant inertia {1 + error:.1f}× the model, steps",
            steps=CASE2_STEPS,
            duration=_CASE2_DURATION,
            disturbance=Disturbance.constant_deg(*CASE1_DISTURBANCE_DEG, inertia_error=error),
        )

    return make


def _case2_nominal() -> Scenario:
    return _case2(0.3)().with_(
        name="case2_nominal",
        description="Case 2's steps without disturbance or inertia error",
        disturbance=Disturbance.none(),
    )


def _rotor_failure() -> Scenario:
    return _case1_nominal().with_(
        name="rotor_failure",
        description="Rotor 1 failed (known to the allocator), step (10, 10, 0) deg",
        failed_rotors=(1,),
    )


_REGISTRY: dict[str, Callable[[], Scenario]] = {
    "case1": _case1,
    "case1_nominal": _case1_nominal,
    "case2_plus30": _case2(0.3),
    "case2_minus30": _case2(-0.3),
    "case2_nominal": _case2_nominal,
    "rotor_failure": _rotor_failure,
}


def names() -> list[str]:
    """Names of the built-in scenarios."""
    return list(_REGISTRY)


def get(name: str) -> Scenario:
    """The built-in scenario ``name`` (see :func:`names`)."""
    try:
        return _REGISTRY[name]()
    except KeyError:
        raise ParameterError(f"scenario {name!r} is unknown; choose one of {', '.join(_REGISTRY)}") from None
