#!/usr/bin/env bash
# The project's whole test suite: what CI runs (.ci/run) and what the README gives.
#
# Works in a fresh virtual environment and on a fresh machine of the project's kind
# (Rust, Python 3.10+): it installs what the build needs when it is missing (pip, maturin,
# the rustfmt and clippy components), then builds and tests. Each stage says in one line
# what it does.
#
# Environment (all optional):
#   PYTHON                 the interpreter to use (default: python, else python3)
#   UAMGPR_CHECK_STAGES    run only these stages, space-separated, of:
#                          install rustfmt clippy rustdoc cargo-test no-std typing docs pytest
#   UAMGPR_PYTEST_ARGS     arguments for pytest instead of the whole suite
#   UAMGPR_SLOW=1          also run the slow tests (the README's commands in a fresh
#                          virtual environment); CI=true implies it
set -euo pipefail
cd "$(dirname "$0")/.."

# Keep in step with [build-system] requires in pyproject.toml (tests/test_check_script.py).
MATURIN_REQUIREMENT='maturin>=1.14,<2'
STAGES="${UAMGPR_CHECK_STAGES:-install rustfmt clippy rustdoc cargo-test no-std typing docs pytest}"
if [[ -z "${PYTHON:-}" ]]; then
    if command -v python >/dev/null 2>&1; then PYTHON=python; else PYTHON=python3; fi
fi

selected() { [[ " $STAGES " == *" $1 "* ]]; }
stage() { echo "== $1: $2"; }

if selected install; then
    stage install "build uamgpr._core (maturin, release), install this tree editable with its test extras into $("$PYTHON" -c 'import sys; print(sys.prefix)') (it replaces any uamgpr installed there), and build the FMU binary of uamgpr fmu into the package (cargo, release)"
    if ! "$PYTHON" -m pip --version >/dev/null 2>&1; then
        echo "   pip is missing: installing it with ensurepip"
        "$PYTHON" -m ensurepip --upgrade >/dev/null
    fi
    if ! "$PYTHON" -c 'import maturin' >/dev/null 2>&1; then
        echo "   maturin is missing: installing $MATURIN_REQUIREMENT (the build backend)"
        "$PYTHON" -m pip install --quiet "$MATURIN_REQUIREMENT"
    fi
    "$PYTHON" -m pip install --quiet --no-build-isolation -e '.[test]'
    # The shared library uamgpr fmu packages as binaries/linux64/<modelIdentifier>.so
    # (python/uamgpr/firmware/fmu.py finds it there; a build artefact, ignored by git).
    cargo build --quiet --release -p uam-fmu
    mkdir -p python/uamgpr/firmware/_fmu/linux64
    cp "${CARGO_TARGET_DIR:-target}/release/libuam_fmu.so" python/uamgpr/firmware/_fmu/linux64/uamgpr_autopilot.so
    # Headless Chromium for the screenshots of the documentation site (tests/test_docs_site.py),
    # from Debian's packages, under CI where the machine is ours to change.
    if [[ "${CI:-}" == true ]] && ! command -v chromium >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 \
        && [[ "$(id -u)" == 0 ]]; then
        echo "   chromium is missing: installing Debian's chromium package (the docs site's screenshots)"
        apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    fi
fi

if selected rustfmt || selected clippy; then
    missing=()
    cargo fmt --version >/dev/null 2>&1 || missing+=(rustfmt)
    cargo clippy --version >/dev/null 2>&1 || missing+=(clippy)
    if ((${#missing[@]})); then
        echo "   ${missing[*]} missing: rustup component add ${missing[*]}"
        rustup component add "${missing[@]}"
    fi
fi

if selected rustfmt; then
    stage rustfmt "formatting of the workspace and of the no_std check crate (cargo fmt --check)"
    cargo fmt --all --check
    (cd tests/no_std_check && cargo fmt --check)
fi

if selected clippy; then
    stage clippy "lints of every target of the workspace (the core, the trainer, both bindings), warnings as errors"
    cargo clippy --workspace --all-targets -- -D warnings
fi

if selected rustdoc; then
    stage rustdoc "the Rust API docs of the core, the trainer, the C ABI and the FMU build with every intra-doc link resolved (cargo doc, warnings as errors)"
    RUSTDOCFLAGS="-D warnings" cargo doc --no-deps -p uam-core -p uam-train -p uam-ffi -p uam-fmu
fi

if selected cargo-test; then
    stage cargo-test "the Rust tests of uam-core (with the doc tests of its README and main types), of the trainer (uam-train), of the C ABI with its header drift check and of the FMU's fmi2 functions (release)"
    cargo test -p uam-core --release
    cargo test -p uam-train --release
    cargo test -p uam-ffi --release
    cargo test -p uam-fmu --release
fi

if selected no-std; then
    stage no-std "no_std proof: a #![no_std] crate with its own panic handler links uam-core and an exported f32 model, and predicts the golden values (cargo test)"
    (cd tests/no_std_check && cargo build --release && cargo test --release)
fi

if selected typing; then
    stage typing "type stubs against the native module (stubtest), and mypy --strict on the package"
    "$PYTHON" -m mypy.stubtest uamgpr._core
    "$PYTHON" -m mypy
fi

if selected docs; then
    stage docs "the documentation site (mkdocs.yml: docs/, the README, the API reference from the package and its stubs) builds with every link resolved and no warning (mkdocs build --strict)"
    "$PYTHON" -m mkdocs build --strict --quiet
fi

if selected pytest; then
    if [[ "${UAMGPR_SLOW:-}" == 1 || "${CI:-}" == true ]]; then
        export UAMGPR_SLOW=1
        slow="with the slow tests"
    else
        slow="without the slow tests (UAMGPR_SLOW=1 or CI=true runs them)"
    fi
    if [[ -n "${UAMGPR_PYTEST_ARGS:-}" ]]; then
        stage pytest "the Python tests selected by UAMGPR_PYTEST_ARGS, $slow"
        # shellcheck disable=SC2086  # the selection is a list of words on purpose
        "$PYTHON" -m pytest $UAMGPR_PYTEST_ARGS
    else
        stage pytest "the Python test suite, $slow"
        "$PYTHON" -m pytest
    fi
fi
