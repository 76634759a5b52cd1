"""A flight's HTML report (issue 21): every panel of Flight Review's set is there, the gyro
spectrum is Welch's (scipy's, with the same window, as the reference), and in headless
Chromium with every network name unresolvable the page loads, logs no console error,
requests nothing and renders non-blank."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import uamgpr
from uamgpr import ParameterError
from uamgpr.cli import main

pytest.importorskip("bokeh")
from uamgpr.sim.report_html import flight_report_html, gyro_psd, save_flight_report  # noqa: E402


@pytest.fixture(scope="module")
def flown() -> tuple[uamgpr.SimulationResult, uamgpr.SimulationResult]:
    sc = uamgpr.scenarios.get("rotor_failure_midflight").with_(duration=5.0)
    return uamgpr.simulate(sc, uamgpr.Estimator.indi(sc.vehicle, 1e-3)), uamgpr.simulate(sc.disturbance_free())


def test_every_panel_is_there(flown: tuple) -> None:
    result, nominal = flown
    page = flight_report_html(result, nominal)
    for title in ("roll: attitude and command", "pitch: attitude and command", "yaw: attitude and command",
                  "body rates and rate command", "throttle commands (saturation at 0 and 1 marked)",
                  "(indi) and the true disturbance", "wind at the vehicle (NED)",
                  "measured gyro: power spectral density", "disturbance-free flight", "rotor 8"):  # fmt: skip
        assert title in page, title
    # Without an estimator there is no estimate panel (it would be all zero).
    plain = uamgpr.simulate(result.scenario)
    assert "disturbance estimate" not in flight_report_html(plain)


def test_the_gyro_spectrum_is_welchs(flown: tuple) -> None:
    signal = pytest.importorskip("scipy.signal")
    result, _ = flown
    rates = np.degrees(result.measured_rates)
    freq, psd = gyro_psd(rates, 1e-3)
    n = 1000
    f_ref, p_ref = signal.welch(rates, fs=1e3, window=np.hanning(n), nperseg=n, noverlap=n // 2, axis=0,
                                detrend="constant", scaling="density")  # fmt: skip
    np.testing.assert_allclose(freq, f_ref)
    np.testing.assert_allclose(psd, p_ref, rtol=1e-9, atol=1e-12 * p_ref.max())


def test_bad_input_is_named(flown: tuple, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    result, nominal = flown
    empty = uamgpr.SimulationResult(scenario=result.scenario, **{k: v[:0] for k, v in result.arrays().items()})
    with pytest.raises(ParameterError, match="no samples"):
        flight_report_html(empty)
    short = uamgpr.SimulationResult(scenario=nominal.scenario, **{k: v[:10] for k, v in nominal.arrays().items()})
    with pytest.raises(ParameterError) as info:
        flight_report_html(result, short)
    assert info.value.field == "nominal"
    assert main(["simulate", "case1", "--duration", "0.2", "--out", str(tmp_path / "a.npz"), "--html",
                 str(tmp_path / "a.txt")]) == 2  # fmt: skip
    assert "--html" in capsys.readouterr().err


@pytest.mark.skipif(shutil.which("chromium") is None, reason="needs Debian's chromium (tests/check.sh installs it under CI)")
def test_the_report_loads_offline_in_headless_chromium(flown: tuple, tmp_path: Path) -> None:
    import matplotlib.image

    result, nominal = flown
    page = save_flight_report(result, tmp_path / "flight.html", nominal)
    shot = tmp_path / "flight.png"
    proc = subprocess.run(
        ["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--window-size=1280,1800",
         "--virtual-time-budget=8000", "--enable-logging=stderr", "--v=0",
         "--host-resolver-rules=MAP * ~NOTFOUND",  # no network name resolves: a request would fail, and say so
         f"--screenshot={shot}", page.as_uri()],
        capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    log = proc.stderr
    assert proc.returncode == 0, log[-2000:]
    assert "document idle" in log  # bokeh rendered the document
    for bad in ("ERROR:CONSOLE", "Uncaught", "ERR_NAME_NOT_RESOLVED", "Failed to load resource"):
        assert bad not in log, bad
    image = np.asarray(matplotlib.image.imread(shot))[..., :3]
    assert image.std() > 0.05 and (image.mean(axis=2) < 0.6).mean() > 0.005  # lines and text, not a blank page
