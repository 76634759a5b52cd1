"""Golden vectors in single precision: the C program ``tests/ffi/golden_f32.c`` links the
static library and flies case 1 and case 2 (±30 % inertia) through ``uamgpr_init_f32``
and ``uamgpr_step_f32`` with the compensator of ``uamgpr export --dtype f32``, its
measurements rounded to float; its outputs are compared with the f64 reference of the
Python API (``test_ffi_golden.reference``) step by step against a bound derived from f32
unit roundoff (``f32_bounds``: a first-order forward error analysis of the GP mean, of
the autopilot's equations in the core's order of operations, and of the pseudo-inverse
allocation), evaluated at every step. The replay is open loop (the same measurements
every step) and the paper's features hold no state, so each step's error is that step's
alone. Measured and derived figures are printed (``pytest -s``)."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from conftest import effectiveness_by_hand
from f32_bounds import Err, autopilot, gp_mean, gp_queries, throttle_bound
from test_ffi_golden import CASES, ROOT, build, fly_c, reference, trained
from uamgpr.data import DEFAULT_FEATURES
from uamgpr.export import core_parts, export_compensator

pytestmark = pytest.mark.skipif(
    shutil.which("cc") is None or shutil.which("cargo") is None, reason="needs a C compiler and cargo"
)


def export_f32(case: dict[str, Any], out: Path) -> None:
    export_compensator(case["models"], out, allocation=case["scenario"].allocation, dtype="float32")


def ratio(measured: np.ndarray, bound: np.ndarray) -> float:
    return float(np.max(measured / np.maximum(bound, np.finfo(float).tiny)))


@pytest.mark.parametrize("name", list(CASES))
def test_c_program_flies_in_f32_within_the_derived_bound(name: str, tmp_path: Path) -> None:
    case = trained(name)
    export_f32(case, tmp_path)
    inputs, expected = reference(case)
    exe = build(tmp_path, str(ROOT / "tests/ffi/golden_f32.c"))
    report = fly_c(exe, tmp_path, inputs)
    assert report["init"] == "0" and int(report["steps"]) == len(inputs) == CASES[name]
    out = np.fromfile(tmp_path / "outputs.bin", dtype=np.float32).reshape(-1, 22).astype(np.float64)
    assert np.all(out[:, 21] == 0.0), "every recorded step succeeds"
    assert np.all(np.isfinite(out))
    scenario = case["scenario"]
    lines = [f"{name} ({len(inputs)} steps), f32 C against the f64 reference: max |error| / max bound / max ratio"]

    # The GP estimate: the mean recomputed here in numpy from the exported parts must be
    # the f64 reference's (so the bound is about the right formula), then the bound.
    parts = [core_parts(m) for m in case["models"]]
    queries = gp_queries(inputs, DEFAULT_FEATURES)
    est_bound = np.empty((len(inputs), 3))
    for a in range(3):
        mu, est_bound[:, a] = gp_mean(parts[a], queries[a])
        np.testing.assert_allclose(mu, expected[:, 8 + a], rtol=0, atol=1e-10 * (1 + np.abs(mu).max()))
    est_err = np.abs(out[:, 8:11] - expected[:, 8:11])
    assert np.all(est_err <= est_bound), f"estimate: ratio {ratio(est_err, est_bound):.3g}"
    lines.append(f"  estimate (rad/s²): {est_err.max():.3g} / {est_bound.max():.3g} / {ratio(est_err, est_bound):.3g}")

    # The autopilot's commands, with the estimate's bound fed in.
    ap = autopilot(inputs, expected[:, 8:11], est_bound, scenario.vehicle, scenario.gains)
    columns = {"rate_command": slice(14, 17), "moment_command": slice(17, 20), "thrust_command": slice(20, 21)}
    for key, cols in columns.items():
        value, bound = ap[key].v.reshape(len(inputs), -1), ap[key].e.reshape(len(inputs), -1)
        np.testing.assert_allclose(value, expected[:, cols], rtol=1e-9, atol=1e-9)
        err = np.abs(out[:, cols] - expected[:, cols])
        assert np.all(err <= bound), f"{key}: ratio {ratio(err, bound):.3g}"
        lines.append(f"  {key}: {err.max():.3g} / {bound.max():.3g} / {ratio(err, bound):.3g}")

    # The throttles where the allocation is Ψ⁺w inside the box (the saturation-aware
    # allocator's common case) with room for the bound: there the derived bound holds.
    psi = effectiveness_by_hand(scenario.vehicle)
    wrench = Err(
        np.column_stack([ap["thrust_command"].v, ap["moment_command"].v]),
        np.column_stack([ap["thrust_command"].e, ap["moment_command"].e]),
    )
    t_bound = throttle_bound(psi, wrench)
    u_pinv = wrench.v @ np.linalg.pinv(psi).T
    inside = np.all((u_pinv - t_bound > 0.0) & (u_pinv + t_bound < 1.0), axis=1)
    np.testing.assert_allclose(u_pinv[inside], expected[inside, :8], rtol=0, atol=1e-9)
    t_err = np.abs(out[:, :8] - expected[:, :8])
    assert inside.sum() > 0.9 * len(inputs) if name != "case2_plus30" else inside.any()
    assert np.all(t_err[inside] <= t_bound[inside]), f"throttle: ratio {ratio(t_err[inside], t_bound[inside]):.3g}"
    lines.append(
        f"  throttle, {inside.sum()} steps inside the box: {t_err[inside].max():.3g} / {t_bound[inside].max():.3g} / "
        f"{ratio(t_err[inside], t_bound[inside]):.3g}"
    )
    if (~inside).any():
        # Saturated steps (the active-set allocator; no derived bound): measured only. The
        # throttles that give the (nearly) same wrench are not unique there, so compare the
        # wrench they produce too, relative to the largest the rotors can produce per axis.
        achieved = (out[:, :8] - expected[:, :8]) @ psi.T
        reach = np.abs(psi).sum(axis=1)
        w_err = np.abs(achieved[~inside]) / reach
        lines.append(
            f"  throttle, {(~inside).sum()} saturated steps (measured only): {t_err[~inside].max():.3g}; "
            f"the wrench they produce, relative to each axis's reach: {w_err.max():.3g}"
        )
    var = expected[:, 11:14]
    rel = np.abs(out[:, 11:14] - var) / np.maximum(var, np.finfo(float).tiny)
    lines.append(f"  variance, relative (measured only): {rel.max():.3g}")
    print("\n".join(lines))

    # Bad input at the f32 boundary: an error code, the last valid throttles, never NaN.
    assert report["nan_status"] == "8" and report["nan_keeps_last"] == "1" and report["nan_output_has_nan"] == "0"
    assert report["inf_status"] == "8" and report["inf_keeps_last"] == "1"
    assert report["version_status"] == "3" and report["uninitialised_step"] == "4"
    assert report["not_initialised"] == "0" and report["f64_on_f32_storage"] == "0"
