#!/usr/bin/env bash
# The whole test suite: formatting, lints, the no_std build, the Rust tests, then the Python
# package (built in release mode and installed into the current interpreter) and its tests.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== cargo fmt --check"
cargo fmt --all --check
echo "== cargo clippy (workspace, all targets)"
cargo clippy --workspace --all-targets -- -D warnings
echo "== gnc-core without std"
cargo build -p gnc-core --no-default-features
echo "== cargo test"
# Property tests draw the same cases on every machine and every run (saved failures in
# tests/*.proptest-regressions are replayed first); scripts/soak.sh explores fresh seeds.
PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261212}" cargo test
echo "== benchmarks compile"
cargo bench --no-run -q
echo "== python package"
python3 -m pip install -q ".[test]"
echo "== pytest"
python3 -m pytest -q tests
