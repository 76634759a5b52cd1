"""Property tests of the surfaces the hostile probe covers (issue 22), at fixed budgets:
firmware export options, the one file writer, a corrupted campaign store, the CLI's
campaign verbs and the binding's argument names. Each draw ends in a clear refusal (a
one-line ``UamgprError`` naming what to fix, or a ``TypeError`` naming the argument) or
in a correct, whole result; never a traceback, a half-written file or a foreign error."""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import stat
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import uamgpr
from uamgpr import Estimator, ParameterError, VehicleParams
from uamgpr._io import atomic_write, current_umask
from uamgpr.campaign import Campaign, load_table
from uamgpr.campaign.spec import EXAMPLE_SPEC
from uamgpr.cli import main
from uamgpr.errors import UamgprError
from uamgpr.firmware.export import HEADER_NAME, RUST_NAME, export_compensator

from contexts import context
from test_hostile_gp_cli import hostile_values, outcome

BUDGET = settings(max_examples=40, deadline=None, derandomize=True,
                  suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])  # fmt: skip


@pytest.fixture(scope="module")
def models() -> list[uamgpr.GaussianProcess]:
    x = np.random.default_rng(0).normal(size=(12, 2)) * 0.1
    return [uamgpr.GaussianProcess(optimize=False).fit(x, np.sin(5.0 * x[:, 0]) * (k + 1), context=context(2))
            for k in range(3)]  # fmt: skip


# ---------------------------------------------------------------- export options

EXPORT_OPTIONS = {"dtype": "float64", "allocation": "saturation_aware", "with_variance": True,
                  "actuator_time_constant": 0.0}  # fmt: skip


@BUDGET
@given(st.sampled_from(sorted(EXPORT_OPTIONS)), st.one_of(hostile_values(max_leaves=2), st.sampled_from(
    ["float32", "f32", "pseudo_inverse", 0.02, 1e308, -0.0, False])))
def test_an_export_is_whole_or_refused_by_name(models: list[Any], tmp_path: Path, option: str, value: Any) -> None:
    out = tmp_path / f"export-{option}-{abs(hash(repr(value)))}"
    shutil.rmtree(out, ignore_errors=True)  # hypothesis reuses tmp_path across examples
    kind, result = outcome(lambda: export_compensator(models, out, **{**EXPORT_OPTIONS, option: value}))
    if kind == "error":
        assert isinstance(result, ParameterError) and option in str(result), result
        assert not out.exists() or not any(out.iterdir()), "a refused export left files"
        return
    header, module = result
    assert {p.name for p in out.iterdir()} == {HEADER_NAME, RUST_NAME}, "an export is the pair, nothing else"
    # The pair agrees: the module carries the header's digest (a mismatched pair would not).
    digest = header.read_text().split('#define UAMGPR_MODEL_SHA256 "', 1)[1][:64]
    assert f'pub const SHA256: &str = "{digest}";' in module.read_text()
    assert not re.search(r"[\s,{(]-?(nan|inf)f?[\s,})]", header.read_text()), "a value that does not compile"


# ---------------------------------------------------------------- the one writer

TARGETS = ("new", "nested", "file", "directory", "fifo", "link to a file", "dangling link", "through a file")


@BUDGET
@given(st.sampled_from(TARGETS), st.integers(0o400, 0o777), st.sampled_from([0o022, 0o077, 0o002]),
       st.binary(max_size=64))  # fmt: skip
def test_the_writer_writes_whole_files_or_refuses_by_name(tmp_path: Path, target: str, mode: int, umask: int,
                                                          payload: bytes) -> None:  # fmt: skip
    root = Path(os.fspath(tmp_path)) / f"w{abs(hash((target, mode, umask, payload)))}"
    root.mkdir()
    path = {"new": root / "a.bin", "nested": root / "n" / "e" / "a.bin", "through a file": root / "f" / "a.bin"}.get(
        target, root / "a.bin")
    if target in ("file", "link to a file"):
        real = root / ("a.bin" if target == "file" else "real.bin")
        real.write_bytes(b"old")
        real.chmod(mode)
        if target == "link to a file":
            path.symlink_to(real)
    elif target == "directory":
        path.mkdir()
    elif target == "fifo":
        os.mkfifo(path)
    elif target == "dangling link":
        path.symlink_to(root / "nowhere.bin")
    elif target == "through a file":
        (root / "f").write_bytes(b"")
    before = sorted(p.name for p in root.rglob("*"))
    old = os.umask(umask)
    try:
        kind, result = outcome(lambda: atomic_write(path, lambda f: f.write(payload)))
        mask = current_umask()
    finally:
        os.umask(old)
    assert mask == umask
    if kind == "error":
        assert isinstance(result, ParameterError) and result.field == "path", result
        assert target in ("directory", "fifo", "through a file"), f"{target} refused: {result}"
        assert sorted(p.name for p in root.rglob("*")) == before, "a refusal changed the directory"
        return
    assert target not in ("directory", "fifo"), f"a {target} was replaced"
    assert path.is_file() and not path.is_symlink() and path.read_bytes() == payload
    want = mode & 0o777 if target in ("file", "link to a file") else 0o666 & ~umask
    assert stat.S_IMODE(path.stat().st_mode) == want
    assert not [p for p in root.rglob("*.tmp")], "a temporary file was left"


# ---------------------------------------------------------------- a corrupted store


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    text = EXAMPLE_SPEC.replace('controllers = ["baseline", "observer", "gpr"]', 'controllers = ["baseline"]')
    text = text.replace("runs = 200", "runs = 3")
    text = text[: text.index("[models]")] + text[text.index("[report]") :]
    out = tmp_path_factory.mktemp("store") / "c"
    Campaign.from_toml(text).run(out=out)
    return out


@BUDGET
@given(st.data())
def test_a_corrupted_store_is_one_clear_error(store: Path, tmp_path: Path, data: st.DataObject) -> None:
    copy = tmp_path / "c"
    shutil.rmtree(copy, ignore_errors=True)  # hypothesis reuses tmp_path across examples
    shutil.copytree(store, copy)
    db = copy / "campaign.sqlite"
    raw = bytearray(db.read_bytes())
    how = data.draw(st.sampled_from(["truncate", "flip", "zero page", "garbage", "empty"]))
    if how == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw) - 1))]
    elif how == "flip":
        for at in data.draw(st.lists(st.integers(0, len(raw) - 1), min_size=1, max_size=8)):
            raw[at] ^= data.draw(st.integers(1, 255))
    elif how == "zero page":
        page = data.draw(st.integers(0, len(raw) // 4096))
        raw[page * 4096 : (page + 1) * 4096] = bytes(len(raw[page * 4096 : (page + 1) * 4096]))
    elif how == "garbage":
        raw = bytearray(data.draw(st.binary(min_size=1, max_size=200)))
    else:
        raw = bytearray()
    db.write_bytes(bytes(raw))
    kind, result = outcome(lambda: load_table(copy))
    if kind == "error":
        # The file, or the stored spec's key that no longer reads (the store's own field).
        assert "campaign.sqlite" in str(result) or "the stored spec" in str(result), result
    else:
        assert len(result.rows) <= 3  # a flip in unused bytes: the stored runs, no more


# ---------------------------------------------------------------- the CLI's campaign verbs

tokens = st.one_of(st.sampled_from(["--out", "--runs", "--html", "--worst", "--replay", "--controller", "--dry-run",
                                    "--format", "-1", "0", "10000000000000000000000", "nan", "", ".", "/dev/null",
                                    "baseline", "gpr", "x.toml", "--frobnicate", "\x00"]),
                   st.text(max_size=6))  # fmt: skip


@BUDGET
@given(st.sampled_from(["run", "table", "replay", "report", "example"]), st.lists(tokens, max_size=5))
def test_campaign_verbs_refuse_by_name_without_a_traceback(store: Path, tmp_path: Path, verb: str,
                                                           rest: list[str]) -> None:  # fmt: skip
    argv = ["campaign", verb, *[str(store) if t == "." and verb != "run" else t for t in rest]]
    err, out = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            try:
                code = main(argv)
            except SystemExit as e:
                code = e.code
    except UamgprError as e:
        pytest.fail(f"{argv}: an exception escaped the CLI: {e!r}")
    finally:
        os.chdir(cwd)
    message = err.getvalue()
    assert "Traceback" not in message, (argv, message)
    if code not in (0, None):
        assert message.strip(), f"{argv}: exit {code} without a message"


# ---------------------------------------------------------------- the binding's argument names

CALLS = {
    "Allocator": (lambda **k: uamgpr.Allocator(**k), {"params": VehicleParams(), "method": "saturation_aware",
                                                     "failed_rotors": None}),
    "Autopilot": (lambda **k: uamgpr.Autopilot(**k), {"params": VehicleParams(), "gains": None,
                                                     "allocation": "saturation_aware", "failed_rotors": None}),
    "Estimator.indi": (lambda **k: Estimator.indi(**k), {"model": VehicleParams(), "dt": 1e-3, "cutoff_hz": 20.0}),
    "Estimator.observer": (lambda **k: Estimator.observer(**k), {"model": VehicleParams(), "gain": [10.0, 10.0, 10.0]}),
    "Estimator.oracle": (lambda **k: Estimator.oracle(**k), {"disturbance": [0.1, 0.2, 0.3]}),
}  # fmt: skip


@BUDGET
@given(st.sampled_from(sorted(CALLS)), st.data())
def test_a_binding_error_names_the_argument(name: str, data: st.DataObject) -> None:
    call, valid = CALLS[name]
    argument = data.draw(st.sampled_from(sorted(valid)))
    value = data.draw(st.one_of(hostile_values(max_leaves=2), st.sampled_from([VehicleParams(), uamgpr.AutopilotGains()])))
    try:
        call(**{**valid, argument: value})
    except UamgprError as e:
        assert "\n" not in str(e)
        named = getattr(e, "field", "") or ""
        assert argument in named or argument in str(e), (name, argument, e)
    except TypeError as e:
        text = " ".join([str(e), *getattr(e, "__notes__", [])])
        assert argument in text, (name, argument, text)
