"""Allocation from Python: Ψ against an independent construction, and hypothesis
properties through the bindings."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import effectiveness_by_hand
from hypothesis import given, settings
from hypothesis import strategies as st

import uamgpr

throttles = st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8).map(np.array)


def test_effectiveness_and_pseudo_inverse(paper: uamgpr.VehicleParams) -> None:
    alloc = uamgpr.Allocator(paper, method="pseudo_inverse")
    psi = effectiveness_by_hand(paper)
    np.testing.assert_allclose(alloc.effectiveness, psi, rtol=1e-14)
    # Eq. 54 against numpy's SVD-based pseudo-inverse.
    np.testing.assert_allclose(alloc.pseudo_inverse, np.linalg.pinv(psi), rtol=1e-10, atol=1e-16)


@settings(max_examples=300, deadline=None)
@given(throttles)
def test_feasible_wrench_is_reproduced(u: np.ndarray) -> None:
    alloc = uamgpr.Allocator(uamgpr.VehicleParams())
    w = effectiveness_by_hand(uamgpr.VehicleParams()) @ u
    out = alloc.allocate(w[0], w[1:])
    scale = np.array([3145.0 * 2, 3145.0, 6290.0, 157.25])
    assert np.abs((out.achieved - w) / scale).max() < 1e-9
    assert ((out.throttle >= 0) & (out.throttle <= 1)).all()


def _feasible_with_margin(psi: np.ndarray, w: np.ndarray, margin: float = 1e-6) -> bool:
    """Whether some throttle in [margin, 1 − margin]^8 produces ``w`` exactly: a linear
    programme (scipy's HiGHS), independent of the allocator."""
    from scipy.optimize import linprog

    res = linprog(np.zeros(8), A_eq=psi, b_eq=w, bounds=[(margin, 1.0 - margin)] * 8, method="highs")
    return bool(res.status == 0)


WRENCH_SCALE = np.array([3145.0 * 2, 3145.0, 6290.0, 157.25])


@settings(max_examples=300, deadline=None)
@given(
    st.one_of(
        # Anywhere in a box much larger than what the rotors can produce ...
        st.tuples(st.floats(-12000, 0), st.floats(-8000, 8000), st.floats(-15000, 15000), st.floats(-1000, 1000)),
        # ... and near hover, where most wrenches are feasible.
        st.tuples(st.floats(-4500, -1800), st.floats(-1500, 1500), st.floats(-3000, 3000), st.floats(-150, 150)),
    ).map(np.array),
    st.sampled_from(["saturation_aware", "pseudo_inverse"]),
)
def test_achieved_is_what_the_throttles_produce_and_feasible_wrenches_are_met(w: np.ndarray, method: str) -> None:
    """Properties that can fail (``achieved + unallocated == command`` holds by the
    allocator's construction and proves nothing): the throttles are in range; ``achieved``
    is Ψ·throttle with Ψ built by hand (conftest); and the saturation-aware allocator
    leaves nothing unallocated whenever some in-range throttle produces the wrench (a
    linear programme decides, with a margin of 1e-6 against round-off at the boundary)."""
    params = uamgpr.VehicleParams()
    psi = effectiveness_by_hand(params)
    out = uamgpr.Allocator(params, method=method).allocate(w[0], w[1:])
    assert ((out.throttle >= 0) & (out.throttle <= 1)).all()
    np.testing.assert_allclose(out.achieved / WRENCH_SCALE, psi @ out.throttle / WRENCH_SCALE, rtol=0, atol=1e-12)
    if method == "saturation_aware" and _feasible_with_margin(psi, w):
        assert np.abs(out.unallocated / WRENCH_SCALE).max() < 1e-8, (w, out.unallocated)


def test_yaw_saturation_keeps_roll_and_pitch(paper: uamgpr.VehicleParams) -> None:
    # NOTES.md: yaw authority (~157 N·m) is small; a large yaw request must not cost roll/pitch.
    w = np.array([-paper.mass * paper.gravity, 1500.0, -2000.0, 600.0])
    ours = uamgpr.Allocator(paper).allocate(w[0], w[1:])
    clip = uamgpr.Allocator(paper, method="pseudo_inverse").allocate(w[0], w[1:])
    assert np.abs(ours.unallocated[1:3]).max() < 1e-6
    assert np.abs(clip.unallocated[1:3]).max() > 100.0  # the paper's allocator loses roll/pitch
    assert ours.unallocated[3] > 0  # yaw is what gives


@pytest.mark.parametrize("rotor", range(1, 9))
def test_single_failed_rotor_hovers(paper: uamgpr.VehicleParams, rotor: int) -> None:
    alloc = uamgpr.Allocator(paper, failed_rotors=[rotor])
    out = alloc.allocate(-paper.mass * paper.gravity, (0.0, 0.0, 0.0))
    assert out.throttle[rotor - 1] == 0.0
    np.testing.assert_allclose(out.unallocated, 0.0, atol=1e-6)
    np.testing.assert_allclose(alloc.effectiveness, effectiveness_by_hand(paper, (rotor,)), rtol=1e-14)


def test_rotor_failure_scenario_flies(paper: uamgpr.VehicleParams) -> None:
    result = uamgpr.simulate(uamgpr.scenarios.get("rotor_failure"))
    assert (result.throttle[:, 0] == 0).all()
    np.testing.assert_allclose(np.degrees(result.euler[-1]), [10.0, 10.0, 0.0], atol=1e-3)
    assert abs(result.position[-1, 2]) < 0.1


def test_bad_failed_rotor_and_batch_shape(paper: uamgpr.VehicleParams) -> None:
    with pytest.raises(uamgpr.ParameterError, match="failed_rotors"):
        uamgpr.Allocator(paper, failed_rotors=[9])
    with pytest.raises(uamgpr.ParameterError, match="failed_rotors"):
        uamgpr.Allocator(paper, failed_rotors=[1, 2, 3, 4])
    with pytest.raises(uamgpr.ParameterError, match="wrenches"):
        uamgpr.Allocator(paper).allocate_many(np.zeros((3, 3)))
    batch = uamgpr.Allocator(paper).allocate_many([[-3000.0, 0, 0, 0], [-3000.0, 100.0, 0, 0]])
    assert batch.shape == (2, 8)
