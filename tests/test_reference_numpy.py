"""The Rust closed loop against the independent numpy implementation."""

from __future__ import annotations

import numpy as np
from reference_numpy import simulate_numpy

import uamgpr

D_CASE1 = np.radians([50.0, 50.0, 0.0])


def scenario(command_deg: list[float], allocation: str) -> uamgpr.Scenario:
    return uamgpr.Scenario(
        steps=(uamgpr.StepCommand.degrees(0.0, *command_deg),),
        disturbance=uamgpr.Disturbance(rate=(D_CASE1[0], D_CASE1[1], D_CASE1[2])),
        duration=1.0,
        allocation=allocation,
    )


def test_closed_loop_matches_numpy_reference() -> None:
    command = [10.0, -8.0, 1.0]
    ours = uamgpr.simulate(scenario(command, "pseudo_inverse"))
    angles, throttles = simulate_numpy(np.radians(command), D_CASE1, 1.0)
    np.testing.assert_allclose(ours.euler, angles, rtol=0, atol=1e-10)
    np.testing.assert_allclose(ours.throttle, throttles, rtol=0, atol=1e-10)
    # No rotor saturates here, so the default allocator is the pseudo-inverse exactly.
    default = uamgpr.simulate(scenario(command, "saturation_aware"))
    np.testing.assert_allclose(default.euler, ours.euler, rtol=0, atol=1e-13)


def test_yaw_saturation_costs_the_paper_allocator_roll_and_pitch() -> None:
    # A 5 deg yaw step asks for ~384 N·m of yaw against ~157 N·m of authority: the
    # pseudo-inverse then clips every rotor to 0 or 1 and roll/pitch are lost (numpy
    # agrees), while the saturation-aware allocator keeps tracking roll and pitch.
    command = [10.0, -8.0, 5.0]
    clipped = uamgpr.simulate(scenario(command, "pseudo_inverse"))
    angles, _ = simulate_numpy(np.radians(command), D_CASE1, 1.0)
    np.testing.assert_allclose(clipped.euler, angles, rtol=0, atol=1e-10)
    ours = uamgpr.simulate(scenario(command, "saturation_aware"))
    early = clipped.t <= 0.3
    assert np.abs(ours.unallocated[early, 1:3]).max() < 1e-6
    assert np.abs(clipped.unallocated[early, 1:3]).max() > 100.0
    roll_progress = np.degrees(ours.euler[early][-1, 0]), np.degrees(clipped.euler[early][-1, 0])
    assert roll_progress[0] > 3.0 and roll_progress[0] > roll_progress[1] + 1.0
