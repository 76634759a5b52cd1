"""The documentation's shell commands stay true (issue 20, item 4): every line of every
```bash block of README.md and docs/*.md is collected and checked by what it runs.

* ``uamgpr …``: parsed by the CLI's own parser (the command, its options and their
  values exist); then, unless it is one of the long jobs (``reproduce``, ``study``, a
  campaign ``run`` that is not a dry run) or names an input that is a placeholder or was
  not made by an earlier line, run as written in a scratch directory, one per page, in
  the page's order, and it must succeed. A synopsis line's ``[--option value]`` is
  checked with the option; ``a|b`` alternatives with the first; an upper-case
  placeholder (``DIR``, ``SPEC.toml``, ``N``) with a stand-in value, parse only.
* ``python benches/X.py …``: the script exists and compiles; with options, its ``--help``
  runs and lists them (a benchmark is not run: ``benches/`` holds minutes of them).
* ``cargo bench -p P --bench B``: the package has that bench target (``cargo metadata``);
  ``cargo build|test -p P``: the workspace has the package.
* ``pip install '.[extra]'``: the extra is declared in pyproject.toml.
* ``bash tests/check.sh``: the README's test command, run by CI itself (``.ci/run``).
* The cross-compilation recipe of docs/flight-computer.md needs the thumbv7em target and
  the Arm GNU toolchain, which CI does not have: its paths are checked to exist, and its
  commands are listed below as the one exception.

A drifted command (a renamed option) fails: shown once, on a copy of the tour.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from uamgpr.cli import _parse, main
from uamgpr.cli._args import UsageError

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: uamgpr commands too long for the suite: parsed, not run (each has its own test).
LONG = {("reproduce",), ("study",), ("campaign", "run")}
#: The firmware recipe's tools, absent on CI (docs/flight-computer.md).
CROSS_TOOLS = ("rustup", "arm-none-eabi-size", "arm-none-eabi-gcc")
PLACEHOLDER = re.compile(r"^[A-Z][A-Z0-9_]*(\.[a-z0-9]+)?(/\S*)?$|://HOST")
STAND_IN = {"N": "2", "RUN_ID": "0", "S": "case1"}


def shell_lines(text: str) -> list[str]:
    """The commands of the ```bash blocks of `text`: continuations joined, comments and
    blank lines dropped, ``a && b`` split."""
    lines = []
    for block in re.findall(r"```(?:bash|sh)\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            if not words:
                continue
            command: list[str] = []
            for w in [*words, "&&"]:
                if w == "&&":
                    lines.append(shlex.join(command))
                    command = []
                else:
                    command.append(w)
    return lines


def expand(words: list[str]) -> tuple[list[str], bool]:
    """A synopsis line's words as one runnable command, and whether it held a
    placeholder: ``[--x v]`` → ``--x v``, ``a|b`` → ``a``, ``x_{a,b,c}.json`` → three
    words, ``DIR`` → a stand-in."""
    out, placeholder = [], False
    for w in words:
        w = w.strip("[]")
        if "|" in w:
            w = w.split("|")[0]
        brace = re.fullmatch(r"(.*)\{([^}]*)\}(.*)", w)
        parts = [brace[1] + p + brace[3] for p in brace[2].split(",")] if brace else [w]
        for p in parts:
            if PLACEHOLDER.search(p):
                placeholder = True
                p = STAND_IN.get(p, p)
            out.append(p)
    return out, placeholder


def commands() -> list[tuple[Path, str]]:
    return [(page, line) for page in PAGES for line in shell_lines(page.read_text(encoding="utf-8"))]


def test_every_page_with_commands_is_collected() -> None:
    found = {page.name for page, _ in commands()}
    assert {"README.md", "tour.md", "campaigns.md", "benchmarks.md", "gym.md"} <= found, found


def _inputs_missing(args: object, cwd: Path) -> list[str]:
    """The input files or directories a parsed command names that `cwd` does not hold."""
    missing = []
    for name in ("scenario", "models", "model", "spec", "dir", "store", "path", "source"):
        value = getattr(args, name, None)
        for v in value if isinstance(value, list) else [value]:
            if isinstance(v, str) and (v.endswith((".toml", ".json", ".npz")) or name in ("dir", "store")):
                if not (cwd / v).exists():
                    missing.append(v)
    return missing


def run_uamgpr(words: list[str], cwd: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """Parse `words` (after ``uamgpr``) with the CLI's parser, then run them in `cwd`
    unless long, placeholder-bound or missing an input; what was done."""
    argv, placeholder = expand(words)
    if argv == ["--version"]:
        with pytest.raises(SystemExit) as done, contextlib.redirect_stdout(io.StringIO()):
            _parse(argv)
        assert done.value.code == 0
        return "run"
    try:
        with contextlib.redirect_stderr(io.StringIO()) as err:
            args = _parse(argv)
    except (SystemExit, UsageError) as refused:
        why = str(refused) if isinstance(refused, UsageError) else err.getvalue().strip()
        pytest.fail(f"uamgpr {' '.join(argv)}: the CLI refuses it: {why}")
    path = tuple(w for w in argv[:2] if not w.startswith("-"))
    if placeholder or any(path[: len(k)] == k for k in LONG) and "--dry-run" not in argv:
        return "parsed"
    if _inputs_missing(args, cwd):
        return "parsed"
    monkeypatch.chdir(cwd)
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as err:
        code = main(argv)
    assert code == 0, f"uamgpr {' '.join(argv)} exited {code}: {err.getvalue()}"
    return "run"


def check(page: Path, line: str, cwd: Path, monkeypatch: pytest.MonkeyPatch, metadata: dict[str, object]) -> str:
    words = shlex.split(line)
    head = words[0]
    if head == "uamgpr":
        return run_uamgpr(words[1:], cwd, monkeypatch)
    if head == "python" and words[1].startswith("benches/"):
        script = ROOT / words[1]
        assert script.is_file(), f"{page.name}: {words[1]} does not exist"
        source = script.read_text()
        compile(source, str(script), "exec")
        if "argparse" not in source:  # a script without options: its line must give none
            assert len(words) == 2, f"{page.name}: {words[1]} takes no options, the docs give {words[2:]}"
            return "parsed"
        done = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, cwd=ROOT)
        assert done.returncode == 0, f"{words[1]} --help: {done.stderr[-2000:]}"
        for option in (w for w in words[2:] if w.startswith("--")):
            assert option in done.stdout, f"{page.name}: {words[1]} has no option {option}"
        return "parsed"
    if words[:2] == ["cargo", "bench"]:
        package, bench = words[words.index("-p") + 1], words[words.index("--bench") + 1]
        targets = {
            (p["name"], t["name"])
            for p in metadata["packages"]  # type: ignore[attr-defined]
            for t in p["targets"]
            if "bench" in t["kind"]
        }
        assert (package, bench) in targets, f"{page.name}: no bench {bench!r} in {package}"
        return "parsed"
    if words[:2] in (["cargo", "build"], ["cargo", "test"]) and "-p" in words:
        package = words[words.index("-p") + 1]
        names = {p["name"] for p in metadata["packages"]}  # type: ignore[attr-defined]
        assert package in names, f"{page.name}: {line}: no package {package!r} in the workspace"
        return "parsed"
    if words[:2] == ["pip", "install"]:
        extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
        for spec in words[2:]:
            if m := re.fullmatch(r"\.\[([a-z,]+)\]", spec):
                for extra in m[1].split(","):
                    assert extra in extras, f"{page.name}: pip install '.[{extra}]': no such extra"
        return "parsed"
    if words == ["bash", "tests/check.sh"]:
        ci = (ROOT / ".ci" / "run").read_text()
        assert "bash tests/check.sh" in ci, ".ci/run must run the README's test command"
        return "run by CI"
    if page.name == "flight-computer.md" and (head in CROSS_TOOLS or "thumbv7em" in line or head == "cd"):
        for w in words:
            if w.endswith((".c", "no_std_check")):
                assert (ROOT / "tests" / "no_std_check" / Path(w).name).exists() or (ROOT / w).exists(), w
        return "needs the Arm toolchain"
    pytest.fail(f"{page.name}: no check for the command {line!r}: add one to tests/test_docs_commands.py")


def test_every_documented_command_parses_and_the_quick_ones_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cargo = shutil.which("cargo")
    metadata = (
        json.loads(subprocess.run([cargo, "metadata", "--no-deps", "--format-version", "1", "--offline"],
                                  capture_output=True, text=True, cwd=ROOT, check=True).stdout)  # fmt: skip
        if cargo
        else {"packages": []}
    )
    done: dict[str, list[str]] = {}
    for page, line in commands():
        if line.startswith("cargo") and not cargo:
            continue
        cwd = tmp_path / page.stem
        cwd.mkdir(exist_ok=True)
        done.setdefault(check(page, line, cwd, monkeypatch, metadata), []).append(f"{page.name}: {line}")
    print("\n".join(f"{k}: {len(v)}" for k, v in done.items()))
    assert len(done.get("run", [])) >= 10, done.get("run")
    # The quick commands did what the docs say they do.
    assert (tmp_path / "tour" / "turb.ulg").stat().st_size > 0
    assert (tmp_path / "tour" / "r.html").read_text().lstrip().lower().startswith("<!doctype html")
    assert (tmp_path / "tour" / "case2.png").stat().st_size > 0


def test_a_drifted_command_fails_the_collector(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    tour = (ROOT / "docs" / "tour.md").read_text()
    assert "--controller indi --ulog" in tour
    drifted = tour.replace("--controller indi --ulog", "--controller indi --ulog-file", 1)
    lines = [line for line in shell_lines(drifted) if "--ulog-file" in line]
    assert lines
    with pytest.raises(pytest.fail.Exception, match="the CLI refuses it: .*unrecognized arguments: --ulog-file"):
        run_uamgpr(shlex.split(lines[0])[1:], tmp_path, monkeypatch)
