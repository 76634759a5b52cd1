"""The house keeps its shape (issue 17): no import circle in the core crate or in the
Python package, no source file over about 700 lines without a reason stated at its top,
and ``uam-core`` built ``no_std`` (no std feature, no faer) for the C ABI and for the
no_std proof crate.

The graphs are read from the code's own ``use``/``import`` lines, so the test needs no
tool beyond the standard library and cargo.
"""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
from collections.abc import Iterable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "crates" / "uam-core" / "src"
PACKAGE = ROOT / "python" / "uamgpr"
#: Longest source file without a stated reason (lines).
MAX_LINES = 700
#: A file longer than that says why in its first lines with this phrase.
REASON = re.compile(r"long because", re.I)


# ----------------------------------------------------------------------------- graphs


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan), and self-loops."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = 0

    def visit(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_cycle_finder_finds_circles_and_passes_a_dag() -> None:
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == []


# ----------------------------------------------------------------------------- Rust


def rust_modules(src: Path) -> dict[tuple[str, ...], Path]:
    """Module path -> file, for a crate's ``src`` (``lib.rs`` is the root, ``a/mod.rs``
    and ``a.rs`` are ``a``)."""
    out: dict[tuple[str, ...], Path] = {}
    for f in src.rglob("*.rs"):
        parts = list(f.relative_to(src).with_suffix("").parts)
        if parts == ["lib"]:
            parts = []
        elif parts[-1] == "mod":
            parts = parts[:-1]
        out[tuple(parts)] = f
    return out


_COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)
_PATH = re.compile(r"\b(crate|super|self)((?:::[A-Za-z_][A-Za-z0-9_]*)+)")
_USE_GROUP = re.compile(r"\b(crate|super|self)((?:::[A-Za-z_][A-Za-z0-9_]*)*)::\{([^;]*?)\}\s*;", re.S)
_REEXPORT = re.compile(r"pub(?:\([^)]*\))?\s+use\s+([^;]+);", re.S)


def _expand(prefix: str, body: str) -> Iterable[str]:
    """``a::{b, c::{d, e}}`` as its leaf paths."""
    depth, start, items = 0, 0, []
    for i, ch in enumerate(body + ","):
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append(body[start:i].strip())
            start = i + 1
    for item in items:
        if not item:
            continue
        item = item.split(" as ")[0].strip()
        if "::{" in item:
            head, rest = item.split("::{", 1)
            yield from _expand(f"{prefix}::{head}", rest.rsplit("}", 1)[0])
        else:
            yield f"{prefix}::{item}"


def _resolve(module: tuple[str, ...], kind: str, rest: list[str]) -> list[str]:
    base = list(module)
    if kind == "super":
        base = base[:-1]
        while rest and rest[0] == "super":
            base, rest = base[:-1], rest[1:]
    elif kind == "crate":
        base = []
    return base + rest


def rust_graph(src: Path) -> dict[str, set[str]]:
    """File -> files it takes names from, following ``pub use`` re-exports of ``mod.rs``
    and ``lib.rs`` to the file that defines the name (a folder's ``mod.rs`` declaring and
    re-exporting its children is structure, not a dependency)."""
    modules = rust_modules(src)
    texts = {m: _COMMENT.sub("", f.read_text()) for m, f in modules.items()}

    def paths(m: tuple[str, ...]) -> list[list[str]]:
        text = texts[m]
        found: list[list[str]] = []
        for g in _USE_GROUP.finditer(text):
            for leaf in _expand(g.group(1) + g.group(2), g.group(3)):
                kind, *rest = leaf.split("::")
                found.append(_resolve(m, kind, rest))
        for p in _PATH.finditer(_USE_GROUP.sub("", text)):
            found.append(_resolve(m, p.group(1), [s for s in p.group(2).split("::") if s]))
        return found

    # Names a module re-exports, and from where.
    reexports: dict[tuple[str, ...], dict[str, list[str]]] = {}
    for m, text in texts.items():
        table: dict[str, list[str]] = {}
        for r in _REEXPORT.finditer(text):
            body = r.group(1).strip()
            if "::{" in body:
                head, rest = body.split("::{", 1)
                leaves = list(_expand(head, rest.rsplit("}", 1)[0]))
            else:
                leaves = [body]
            for leaf in leaves:
                parts = [s.strip() for s in leaf.split(" as ")[0].split("::")]
                name = leaf.split(" as ")[-1].split("::")[-1].strip()
                if parts[0] in ("crate", "super", "self"):
                    target = _resolve(m, parts[0], parts[1:])
                else:
                    target = list(m) + parts
                table[name] = target
        reexports[m] = table

    def owner(path: list[str], seen: int = 0) -> tuple[str, ...] | None:
        """The module file that defines ``path``'s item."""
        for cut in range(len(path), -1, -1):
            mod = tuple(path[:cut])
            if mod in modules:
                rest = path[cut:]
                if rest and rest[0] in reexports.get(mod, {}) and seen < 16:
                    return owner(reexports[mod][rest[0]] + rest[1:], seen + 1) or mod
                return mod
        return None

    graph: dict[str, set[str]] = {}
    for m in modules:
        name = str(modules[m].relative_to(src))
        edges = graph.setdefault(name, set())
        for p in paths(m):
            o = owner(p)
            if o is None or o == m:
                continue
            # A parent naming its own descendants (module table, re-exports) is structure.
            if o[: len(m)] == m:
                continue
            edges.add(str(modules[o].relative_to(src)))
    return graph


def test_the_rust_reader_follows_reexports(tmp_path: Path) -> None:
    src = tmp_path / "src"
    (src / "a").mkdir(parents=True)
    (src / "lib.rs").write_text("pub mod a;\npub mod b;\npub use a::Thing;\n")
    (src / "a" / "mod.rs").write_text("mod inner;\npub use inner::Thing;\n")
    (src / "a" / "inner.rs").write_text("use crate::b::Other;\npub struct Thing;\n")
    (src / "b.rs").write_text("use crate::Thing; // through two re-exports\npub struct Other;\n")
    graph = rust_graph(src)
    assert graph["a/inner.rs"] == {"b.rs"} and graph["b.rs"] == {"a/inner.rs"}
    assert cycles(graph) == [["a/inner.rs", "b.rs"]]


def test_no_import_circle_in_the_core() -> None:
    found = cycles(rust_graph(CORE))
    assert not found, f"import circles in crates/uam-core/src: {found}"


# ----------------------------------------------------------------------------- Python


def python_graph(package: Path) -> dict[str, set[str]]:
    """Module -> modules of the package it imports (anywhere in the file, ``TYPE_CHECKING``
    blocks excluded)."""
    name = package.name
    modules: dict[str, Path] = {}
    for f in package.rglob("*.py"):
        parts = list(f.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = f

    def imports(tree: ast.Module) -> Iterable[ast.stmt]:
        """Every import statement, in functions too (a lazy import that closes a circle
        only hides it), except under ``if TYPE_CHECKING:``."""
        todo: list[ast.AST] = [tree]
        while todo:
            node = todo.pop()
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                todo.extend(node.orelse)
                continue
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                yield node
            todo.extend(ast.iter_child_nodes(node))

    graph: dict[str, set[str]] = {}
    for mod, f in modules.items():
        is_pkg = f.name == "__init__.py"
        here = mod.split(".") if is_pkg else mod.split(".")[:-1]
        edges = graph.setdefault(mod, set())
        for node in imports(ast.parse(f.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = here[: len(here) - node.level + 1] if node.level else []
                stem = ".".join(base + ([node.module] if node.module else []))
                for a in node.names:
                    sub = f"{stem}.{a.name}"
                    targets.append(sub if sub in modules else stem)
            for t in targets:
                if t.split(".")[0] == name and t in modules and t != mod:
                    # Importing a package runs its __init__; a package importing its own
                    # submodules is structure.
                    if not t.startswith(mod + "."):
                        edges.add(t)
    return graph


def test_the_python_reader_sees_relative_imports(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .sub import x\n")
    (pkg / "sub" / "__init__.py").write_text("from .x import f\n")
    (pkg / "sub" / "x.py").write_text("from ..y import g\nfrom typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .. import z\n")
    (pkg / "y.py").write_text("def late():\n    from .sub.x import f\n")
    (pkg / "z.py").write_text("")
    graph = python_graph(pkg)
    assert graph["pkg.sub.x"] == {"pkg.y"} and graph["pkg.y"] == {"pkg.sub.x"}
    assert cycles(graph) == [["pkg.sub.x", "pkg.y"]]


def test_no_import_circle_in_the_python_package() -> None:
    found = cycles(python_graph(PACKAGE))
    assert not found, f"import circles in python/uamgpr: {found}"


# ----------------------------------------------------------------------------- sizes


def source_files() -> list[Path]:
    files = [*ROOT.glob("crates/*/src/**/*.rs"), *PACKAGE.rglob("*.py"), *PACKAGE.rglob("*.pyi")]
    files += [*ROOT.glob("crates/*/tests/*.rs"), *ROOT.glob("tests/*.py"), *ROOT.glob("benches/*")]
    return sorted(f for f in files if f.is_file())


def test_no_long_file_without_a_reason() -> None:
    long = []
    for f in source_files():
        lines = f.read_text().splitlines()
        if len(lines) > MAX_LINES and not any(REASON.search(line) for line in lines[:25]):
            long.append(f"{f.relative_to(ROOT)} ({len(lines)} lines)")
    assert not long, f"over {MAX_LINES} lines with no 'long because' reason in the first 25 lines: {long}"


# ----------------------------------------------------------------------------- no_std


def features_tree(cwd: Path, *args: str) -> str:
    run = subprocess.run(
        ["cargo", "tree", "--offline", "-e", "features", "-i", "uam-core", *args],
        cwd=cwd, capture_output=True, text=True, check=True,
    )  # fmt: skip
    return run.stdout


@pytest.mark.skipif(shutil.which("cargo") is None, reason="needs cargo")
def test_uam_core_is_no_std_in_every_build() -> None:
    # The whole workspace (feature unification across every member), and the proof crate.
    for cwd, args in ((ROOT, ("--workspace",)), (ROOT / "tests" / "no_std_check", ())):
        tree = features_tree(cwd, *args)
        assert "uam-core" in tree
        enabled = set(re.findall(r'uam-core feature "([^"]+)"', tree))
        assert enabled <= {"default"}, f"uam-core built with features {sorted(enabled)} in {cwd.name}"
    ffi = subprocess.run(
        ["cargo", "tree", "--offline", "-p", "uam-ffi", "-e", "normal", "--prefix", "none"],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    assert "faer" not in ffi, "the C ABI links the trainer's faer"
