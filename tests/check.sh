#!/usr/bin/env bash
# The project's whole test suite: what CI runs (.ci/run) and what the README gives.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== install (maturin release build of uamgpr._core, test extras)"
python -m pip install --quiet --no-build-isolation -e '.[test]'

echo "== rustfmt"
cargo fmt --all --check
(cd tests/no_std_check && cargo fmt --check)

echo "== clippy"
cargo clippy --workspace --all-targets -- -D warnings
cargo clippy -p uam-core --features train --all-targets -- -D warnings

echo "== cargo test (uam-core, with the trainer)"
cargo test -p uam-core --release --features train

echo "== no_std proof: a #![no_std] crate with its own panic handler links uam-core"
(cd tests/no_std_check && cargo build --release)

echo "== type stubs against the native module, and mypy --strict on the package"
python -m mypy.stubtest uamgpr._core
python -m mypy

echo "== pytest"
python -m pytest
