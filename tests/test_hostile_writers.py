"""Hostile inputs of issue 22, the writers, readers and messages: every file the project
writes refuses a target that is not a regular file (a FIFO stays a FIFO, a directory a
directory), a firmware export writes its pair whole or not at all and refuses values that
would not compile, TOML that is not UTF-8 or nests too deeply and a campaign store that is
corrupt or foreign are one error naming the file, and the messages name what was given."""

from __future__ import annotations

import os
import sqlite3
import stat
from pathlib import Path

import numpy as np
import pytest

import uamgpr
from uamgpr import ParameterError
from uamgpr.campaign import Campaign, load_table
from uamgpr.cli import main
from uamgpr.firmware.export import HEADER_NAME, RUST_NAME, export_compensator
from uamgpr.study.reproduce import case_models


@pytest.fixture(scope="module")
def models() -> tuple:
    _, models, _ = case_models(uamgpr.scenarios.get("case1"), seed=0, n_restarts=1)
    return models


def _targets(tmp_path: Path) -> dict[str, Path]:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    directory = tmp_path / "dir"
    directory.mkdir()
    return {"a FIFO": fifo, "a directory": directory}


def test_every_writer_refuses_what_is_not_a_regular_file(tmp_path: Path, models: tuple) -> None:
    sc = uamgpr.scenarios.get("case1").with_(duration=0.2)
    result = uamgpr.simulate(sc)
    writers = {
        "Scenario.save_toml": sc.save_toml,
        "GaussianProcess.save": models[0].save,
        "SimulationResult.save": result.save,
    }
    for kind, target in _targets(tmp_path).items():
        before = os.stat(target).st_mode
        for name, write in writers.items():
            with pytest.raises(ParameterError) as info:
                write(target)
            assert info.value.field == "path", name
            assert f"is {kind}, not a regular file" in str(info.value), name
            assert os.stat(target).st_mode == before, name  # untouched
        assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    # A regular file and a new path are written as before.
    assert sc.save_toml(tmp_path / "new.toml").is_file()
    assert uamgpr.Scenario.from_toml(tmp_path / "new.toml") == sc


def test_an_export_is_whole_or_not_at_all(tmp_path: Path, models: tuple) -> None:
    out = tmp_path / "fw"
    header, module = export_compensator(models, out)
    first = (header.read_bytes(), module.read_bytes())
    # The module's target turned into a directory: refused before either file is
    # replaced, so the pair on disk still matches.
    module.unlink()
    module.mkdir()
    with pytest.raises(ParameterError) as info:
        export_compensator(models, out, dtype="float32")
    assert info.value.field == "out_dir" and "is a directory" in str(info.value)
    assert header.read_bytes() == first[0]
    module.rmdir()
    export_compensator(models, out)
    assert (header.read_bytes(), module.read_bytes()) == first
    assert sorted(p.name for p in out.iterdir()) == sorted([HEADER_NAME, RUST_NAME])


@pytest.mark.parametrize(
    ("kw", "field", "problem"),
    [
        ({"actuator_time_constant": float("nan")}, "actuator_time_constant", "must be finite"),
        ({"actuator_time_constant": float("inf")}, "actuator_time_constant", "must be finite"),
        ({"actuator_time_constant": -1.0}, "actuator_time_constant", "must be >= 0"),
        ({"actuator_time_constant": True}, "actuator_time_constant", "must be a real number"),
        ({"with_variance": "no"}, "with_variance", "must be True or False"),
        ({"with_variance": 1}, "with_variance", "must be True or False"),
    ],
)
def test_an_export_refuses_values_that_would_not_compile_or_init(
    tmp_path: Path, models: tuple, kw: dict, field: str, problem: str
) -> None:
    with pytest.raises(ParameterError) as info:
        export_compensator(models, tmp_path / "fw", **kw)
    assert info.value.field == field and problem in str(info.value)
    assert not (tmp_path / "fw").exists() or not any((tmp_path / "fw").iterdir())


def test_toml_that_cannot_be_read_names_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b'name = "x"\n\xff\xfe = 1\n')
    with pytest.raises(ParameterError) as info:
        uamgpr.Scenario.from_toml(bad)
    assert info.value.field == str(bad) and "not UTF-8 text (byte 11, line 2)" in str(info.value)
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    for read in (uamgpr.Scenario.from_toml, Campaign.from_toml):
        with pytest.raises(ParameterError) as info:
            read(deep)
        assert info.value.field == str(deep) and "nests arrays or tables too deeply" in str(info.value)
    with pytest.raises(ParameterError) as info:
        Campaign.from_toml(bad)
    assert "not UTF-8 text" in str(info.value) and "campaign file" in str(info.value)


def test_a_corrupt_or_foreign_store_is_one_error_naming_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "campaign.sqlite").write_bytes(np.random.default_rng(0).bytes(8192))
    with pytest.raises(ParameterError) as info:
        load_table(corrupt)
    assert info.value.field == str(corrupt / "campaign.sqlite")
    assert "is not a readable campaign store" in str(info.value)
    assert main(["campaign", "report", str(corrupt)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "campaign.sqlite is not a readable campaign store" in err[0]
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    with sqlite3.connect(foreign / "campaign.sqlite") as conn:
        conn.execute("CREATE TABLE songs (title TEXT)")
    with pytest.raises(ParameterError, match=r"an SQLite file of something else \(tables songs\)"):
        load_table(foreign)


def test_messages_name_what_was_given(models: tuple) -> None:
    with pytest.raises(ParameterError) as info:
        uamgpr.Wind(north=10**400)
    assert info.value.field == "wind.north" and "integer too large for a float" in str(info.value)
    with pytest.raises(ParameterError) as info:
        uamgpr.Turbulence("moderate", airspeed=1e308)
    assert info.value.field == "turbulence.airspeed" and "at most 343 m/s" in str(info.value)
    # At the bound it flies, and its series is finite (it was all NaN at 1e308).
    series = uamgpr.Turbulence("moderate", airspeed=343.0).series(1.0, 0.01)
    assert np.all(np.isfinite(series))
    cores = [m.to_core() for m in models]
    for bad, problem in (("u v w", "not one string"), ([1, 2, 3], "must hold names (strings), got a int"),
                         (3, "must be a list of names, got int")):  # fmt: skip
        with pytest.raises(ParameterError) as info:
            uamgpr.Estimator.gpr(cores, bad)  # type: ignore[arg-type]
        assert info.value.field == "features" and problem in str(info.value)


def test_the_command_line_names_an_unknown_flag(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--frobnicate"]) == 2
    assert "unrecognized arguments: --frobnicate" in capsys.readouterr().err
    assert main([]) == 2
    err = capsys.readouterr().err
    assert "a command is required" in err and "export" in err and "upgrade-model" in err


def test_a_new_file_honours_the_umask_and_an_old_one_keeps_its_mode(tmp_path: Path) -> None:
    sc = uamgpr.scenarios.get("case1")
    old = os.umask(0o027)
    try:
        p = sc.save_toml(tmp_path / "new.toml")
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o640
    os.chmod(p, 0o604)
    sc.save_toml(p)
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o604


def test_reproduce_saves_the_models_that_simulate_and_export_read(tmp_path: Path) -> None:
    """``reproduce --save-models``: the CLI's way to the model files ``simulate --model``
    and ``export`` need (issue 22); the saved models predict what the trained ones did."""
    from uamgpr.study.reproduce import reproduce, run_case

    out = tmp_path / "results"
    reproduce(out, cases=("case1",), figures=False, save_models=True)
    files = [out / "models" / f"case1_{axis}.json" for axis in ("roll", "pitch", "yaw")]
    assert all(f.is_file() for f in files)
    trained = run_case("case1").models
    x = np.random.default_rng(3).normal(size=(50, 7))
    for f, model in zip(files, trained):
        np.testing.assert_array_equal(uamgpr.GaussianProcess.load(f).predict(x), model.predict(x))
    paths = [str(f) for f in files]
    assert main(["simulate", "case1", "--controller", "gpr", "--model", *paths, "--out", str(tmp_path / "c1.npz")]) == 0
    assert str(np.load(tmp_path / "c1.npz")["estimator"]) == "gpr"  # the saved result says what flew
    assert main(["export", *paths, "--out", str(tmp_path / "fw")]) == 0
    # A models/ that is a file is refused before any training.
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "models").write_text("not a directory")
    with pytest.raises(ParameterError):
        reproduce(tmp_path / "bad", cases=("case1",), figures=False, save_models=True)
