#!/usr/bin/env bash
# The whole test suite: formatting, lints, the no_std builds (host and bare metal), the Rust
# tests, the C program of the C interface (examples/c/build.sh), then the Python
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
echo "== gnc-core on bare metal (thumbv7em-none-eabihf: Cortex-M4F/M7), without and with serde"
BARE_METAL=thumbv7em-none-eabihf
if [ ! -d "$(rustc --print sysroot)/lib/rustlib/$BARE_METAL" ]; then
    echo "the Rust target $BARE_METAL is not installed: rustup target add $BARE_METAL" >&2
    exit 1
fi
cargo build -p gnc-core --no-default-features --target "$BARE_METAL"
cargo build -p gnc-core --no-default-features --features serde --target "$BARE_METAL"
echo "== cargo test"
# Property tests draw the same cases on every machine and every run (saved failures in
# tests/*.proptest-regressions are replayed first); scripts/soak.sh explores fresh seeds.
PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261212}" cargo test
echo "== cargo test -p lander-sim --features parquet (runs.parquet, its resume)"
cargo test -p lander-sim --features parquet --test resume --test cli --lib
echo "== C interface: examples/c/replay.c against libgnc_core_c.a (flat vectors, log replay)"
bash examples/c/build.sh
echo "== C interface under AddressSanitizer, UndefinedBehaviorSanitizer and valgrind"; bash scripts/check_c.sh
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
