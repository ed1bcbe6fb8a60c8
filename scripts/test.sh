#!/usr/bin/env bash
# The whole test suite: formatting, lints, the no_std build, the Rust tests, then the Python
# package (built in release mode and installed into the virtual environment .venv, created here
# when absent; $PYLANDER_VENV chooses another directory) and its tests.
set -euo pipefail
cd "$(dirname "$0")/.."

VENV="${PYLANDER_VENV:-.venv}"
PY="$VENV/bin/python"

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
echo "== python virtual environment ($VENV)"
if ! { [ -x "$PY" ] && "$PY" -c 'import sys; assert sys.prefix != sys.base_prefix' >/dev/null 2>&1 &&
    "$PY" -m pip --version >/dev/null 2>&1; }; then
    python3 -m venv --clear "$VENV" || {
        echo "cannot create the virtual environment $VENV with \`python3 -m venv\`" \
            "(on Debian/Ubuntu: apt-get install python3-venv)" >&2
        exit 1
    }
    "$PY" -m pip install -q --upgrade pip
fi
"$PY" -m pip install -q "maturin>=1.9.4,<2"
echo "== python package"
"$PY" -m pip install -q ".[test]"
echo "== pytest"
"$PY" -m pytest -q tests
