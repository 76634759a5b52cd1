"""The paper's two cases with the four controllers: the claims of section 4, checked."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

import uamgpr
from uamgpr.cli import main
from uamgpr.metrics import flight_metrics
from uamgpr.reproduce import CASES, CHANGE_TIME, CHANGED_DISTURBANCE_DEG, CONTROLLERS, CaseResult, run_case

AXES = ("roll", "pitch", "yaw")


#: The issue-9 targets hold "over seeds 0-9": all ten with UAMGPR_SLOW=1 (as CI runs, about
#: 3 minutes), seeds 0 and 7 otherwise.
SEEDS = list(range(10)) if os.environ.get("UAMGPR_SLOW") == "1" else [0, 7]


@pytest.fixture(scope="module", params=SEEDS, ids=[f"seed{s}" for s in SEEDS])
def cases(request: pytest.FixtureRequest) -> dict[str, CaseResult]:
    return {case: run_case(case, seed=request.param) for case in CASES}


def test_case1_claims(cases: dict[str, CaseResult]) -> None:
    m = cases["case1"].metrics
    for axis in ("roll", "pitch"):
        # NOTES.md: the uncompensated bias is τ_outer τ_inner d = 2.5 deg.
        assert abs(m["baseline"][axis]["steady_state_error_deg"] - 2.5) <= 0.1
        assert m["gpr"][axis]["steady_state_error_deg"] <= 0.03
        assert m["gpr"][axis]["rmse_vs_disturbance_free_deg"] <= 0.05
        assert m["observer"][axis]["steady_state_error_deg"] <= 0.03
        # Fig. 5(b): through the first second the GPR estimate is the better one.
        assert m["gpr"][axis]["estimate_rmse_first_s_degs2"] < m["observer"][axis]["estimate_rmse_first_s_degs2"]
    # The GP recovers the constant disturbance it was trained on.
    gpr = cases["case1"].flights["gpr"]
    np.testing.assert_allclose(np.degrees(gpr.estimate[:, :2]), 50.0, rtol=0.01)


@pytest.mark.parametrize("case", ["case2_plus30", "case2_minus30"])
def test_case2_claims(cases: dict[str, CaseResult], case: str) -> None:
    m = cases[case].metrics
    for axis in AXES:
        for controller in ("gpr", "observer", "hybrid", "online"):
            per_step = m[controller][axis]["steady_state_error_per_step_deg"]
            assert isinstance(per_step, list) and len(per_step) == len(uamgpr.scenarios.CASE2_STEPS)
            assert max(per_step) <= 0.1, f"{controller} {axis}: {per_step}"
    for axis in ("roll", "pitch"):
        # The baseline keeps a bias of τ_o τ_i d I_plant/I_model (1.3 or 0.7 times 2.5 deg).
        assert m["baseline"][axis]["steady_state_error_deg"] > 0.1
    scale = 1.3 if case.endswith("plus30") else 0.7
    baseline = m["baseline"]["roll"]["steady_state_error_per_step_deg"]
    assert isinstance(baseline, list)
    assert baseline[0] == pytest.approx(2.5 * scale, abs=0.1)


def test_metrics_have_the_documented_keys(cases: dict[str, CaseResult]) -> None:
    keys = {"steady_state_error_deg", "rmse_vs_command_deg", "rmse_vs_disturbance_free_deg"}
    for case in CASES:
        assert set(cases[case].metrics) == set(CONTROLLERS)
        for controller in ("baseline", "observer", "gpr"):
            for axis in AXES:
                got = set(cases[case].metrics[controller][axis])
                assert keys <= got
                est = {"estimate_rmse_degs2", "estimate_rmse_first_s_degs2"}
                assert est <= got if controller != "baseline" else not (est & got)
                assert all(math.isfinite(v) for v in cases[case].metrics[controller][axis].values() if isinstance(v, float))


def test_same_seed_same_metrics_to_the_last_digit() -> None:
    a, b = run_case("case2_plus30", seed=3), run_case("case2_plus30", seed=3)
    assert json.dumps(a.metrics) == json.dumps(b.metrics)
    c = run_case("case2_plus30", seed=4)
    assert json.dumps(a.metrics) != json.dumps(c.metrics)


def test_gpr_reports_its_variance(cases: dict[str, CaseResult]) -> None:
    gpr = cases["case1"].flights["gpr"]
    assert (gpr.estimate_variance >= 0).all() and np.isfinite(gpr.estimate_variance).all()
    assert (cases["case1"].flights["observer"].estimate_variance == 0).all()


def test_reproduce_checks_everything_before_any_work(tmp_path: Path) -> None:
    """A bad argument or output costs no training or flying: the progress callback, the
    first thing ``run_case`` calls, is never reached. (The whole run through the command
    line, its files, umask and warnings: tests/test_cli_subprocess.py.)"""
    from uamgpr.errors import ParameterError
    from uamgpr.reproduce import reproduce

    calls: list[str] = []
    (tmp_path / "file").write_text("x")
    (tmp_path / "res" / "case1_attitude.png").mkdir(parents=True)
    for kwargs, message in [
        ({"out": tmp_path / "file"}, r"^out '.*file': is a file; give a directory"),
        ({"out": tmp_path / "res"}, r"case1_attitude.png in it is a directory"),
        ({"out": tmp_path / "new", "seed": -1}, r"^seed must be an integer in 0 … 2147483647"),
        ({"out": tmp_path / "new", "seed": True}, r"^seed must be an integer"),
        ({"out": tmp_path / "new", "n_points": 257}, r"^n_points must be an integer in 1 … 256 \(the core GP's capacity\), got 257"),
        ({"out": tmp_path / "new", "n_points": 0}, r"^n_points must be an integer in 1 … 256"),
        ({"out": tmp_path / "new", "cases": ("case9",)}, r"^cases has an unknown scenario 'case9'"),
    ]:
        with pytest.raises(ParameterError, match=message):
            reproduce(progress=calls.append, **kwargs)  # type: ignore[arg-type]
    assert calls == [] and not (tmp_path / "new").exists()
    # Without figures, a directory holding a directory where a figure would go is fine.
    assert main(["reproduce", "--out", str(tmp_path / "res"), "--no-figures"]) == 0
    assert json.loads((tmp_path / "res" / "metrics.json").read_text())["case1"]["gpr"]["roll"]["steady_state_error_deg"] <= 0.03


# ---------------------------------------------------------------- beyond the paper (issue 9)


def test_disturbance_change_hybrid_and_online_recover_and_gpr_keeps_the_old_bias(
    cases: dict[str, CaseResult],
) -> None:
    m = cases["disturbance_change"].metrics
    for controller in ("hybrid", "online"):
        for axis in AXES:
            assert m[controller][axis]["steady_state_error_deg"] <= 0.05, (controller, axis)
            assert m[controller][axis]["recovery_time_s"] <= 1.0, (controller, axis)
    # The paper's offline GP keeps compensating (50, 50, 0) deg/s²: after the jump to
    # (−30, 60, 20) its bias is τ_o τ_i |Δd| = 0.05 s² · 80 deg/s² = 4 deg in roll.
    assert m["gpr"]["roll"]["steady_state_error_deg"] == pytest.approx(0.05 * 80.0, rel=0.05)
    assert m["gpr"]["roll"]["recovery_time_s"] is None  # never recovers: "never" in metrics.md


def test_case1_gp_controllers_keep_the_steady_error_and_beat_the_fast_observer_early(
    cases: dict[str, CaseResult],
) -> None:
    m = cases["case1"].metrics
    key = "estimate_rmse_first_s_degs2"
    for controller in ("gpr", "hybrid", "online"):
        for axis in AXES:
            assert m[controller][axis]["steady_state_error_deg"] <= 0.01, (controller, axis)
        for axis in ("roll", "pitch"):
            assert m[controller][axis][key] < m["observer_fast"][axis][key], (controller, axis)


def _best(m: dict, controllers: tuple[str, ...], axis: str, key: str) -> float:
    return min(float(m[c][axis][key]) for c in controllers if c in m)


@pytest.mark.xfail(
    strict=True,
    reason="issue 9 target not met: over seeds 0-9 the better of hybrid and online has 0.56-0.64× the best "
    "observer's RMSE vs nominal at +30 % and 0.50-0.82× at −30 %, not ≤ 0.5×; at +30 % even perfect knowledge "
    "does not reach it (test below; docs/learning.md)",
)
@pytest.mark.parametrize("case", ["case2_plus30", "case2_minus30"])
def test_case2_hybrid_halves_the_best_observers_error(cases: dict[str, CaseResult], case: str) -> None:
    m = cases[case].metrics
    for axis in ("roll", "pitch"):
        ours = _best(m, ("hybrid", "online"), axis, "rmse_vs_disturbance_free_deg")
        assert ours <= 0.5 * _best(m, ("observer", "observer_fast"), axis, "rmse_vs_disturbance_free_deg")


@pytest.mark.xfail(
    strict=True,
    reason="issue 9 target not met: after the disturbance change the hybrid's estimate RMSE equals "
    "observer_fast's (its residual observer does the work, test below) and so is online's, which does not learn yet in the transient after it",
)
def test_disturbance_change_estimates_beat_the_fast_observer(cases: dict[str, CaseResult]) -> None:
    """Below means by more than rounding: the hybrid's and online's estimates agree with
    observer_fast's to a few 1e-3 after the change (the residual-observer test below), so
    a plain ``<`` passed or failed in the last digits from seed to seed (it passed at
    seed 9 by 1e-6); a real improvement must be at least 1 %."""
    m = cases["disturbance_change"].metrics
    key = "estimate_rmse_after_change_degs2"
    for controller in ("hybrid", "online"):
        for axis in ("roll", "pitch"):
            assert m[controller][axis][key] < 0.99 * m["observer_fast"][axis][key], (controller, axis)


def test_case2_plus30_halving_the_observer_needs_more_than_perfect_knowledge(cases: dict[str, CaseResult]) -> None:
    """Why the case-2 +30 % target is out of reach: an autopilot that knows the plant's
    inertia and the disturbance exactly (exact feedback linearisation of the true plant,
    the best any disturbance estimate can stand in for) still leaves an RMSE against the
    nominal response above half the best observer's, because the +30 % plant needs 30 %
    more moment than the nominal one and the rotors saturate on 8 % of the steps."""
    case = cases["case2_plus30"]
    scenario = case.scenario
    perfect = scenario.with_(
        vehicle=scenario.vehicle.with_inertia_scaled(1.0 + scenario.disturbance.inertia_error),
        disturbance=uamgpr.Disturbance(rate=scenario.disturbance.rate),
    )
    flight = uamgpr.simulate(perfect, uamgpr.Estimator.oracle(scenario.disturbance.rate))
    ideal = flight_metrics(flight, case.flights["nominal"], True)
    m = case.metrics
    for axis in ("roll", "pitch"):
        best_observer = _best(m, ("observer", "observer_fast"), axis, "rmse_vs_disturbance_free_deg")
        assert ideal[axis]["saturation_fraction"] > 0.05
        assert ideal[axis]["rmse_vs_disturbance_free_deg"] > 0.5 * best_observer, axis


def test_after_the_change_the_hybrids_residual_observer_matches_the_fast_observer(
    cases: dict[str, CaseResult],
) -> None:
    """After a jump the GP never saw, the hybrid's feed-forward f stays at the old, nearly
    constant disturbance, so its residual observer sees the same step as observer_fast and,
    being the same linear observer (L = 30/s), has the same error dynamics ė = −L e: with G
    the observer's low-pass, d̂_hybrid = G d + (1 − G) f and d̂_fast = G d, which differ by
    the high-passed variation of f only. So over the 2 s after the change the two estimates
    agree to 1 % of the estimate error (measured ≤ 2.3e-3 over seeds 0-9): this is why the
    hybrid cannot beat observer_fast there."""
    flights = cases["disturbance_change"].flights
    hybrid, fast = flights["hybrid"], flights["observer_fast"]
    window = (fast.t >= CHANGE_TIME) & (fast.t < CHANGE_TIME + 2.0)
    error = fast.estimate[window] - np.radians(CHANGED_DISTURBANCE_DEG)
    difference = hybrid.estimate[window] - fast.estimate[window]
    ratio = np.sqrt((difference**2).mean(axis=0) / (error**2).mean(axis=0))
    assert (ratio <= 0.01).all(), ratio


@pytest.mark.parametrize("case", ["case2_plus30", "case2_minus30"])
def test_online_learning_in_case2_does_not_ring(cases: dict[str, CaseResult], case: str) -> None:
    """Learning in flight must not make the estimate wilder than the measurements make the
    observer's: with learning allowed up to 0.05 rad/s the online yaw estimate diverged in
    case 2, and up to 0.01 rad/s it still rang at 18-60× observer_fast's largest yaw
    estimate (seeds 0 and 6). Learning in steady flight only (0.002 rad/s) keeps every
    axis within 1.0-1.3× of it at those seeds (benches/case2_study.py); the bound here is 2×."""
    flights = cases[case].flights
    online = np.abs(flights["online"].estimate).max(axis=0)
    fast = np.abs(flights["observer_fast"].estimate).max(axis=0)
    assert (online <= 2.0 * fast).all(), online / fast
