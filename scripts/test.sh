#!/usr/bin/env bash
# The whole test suite: formatting, lints, the layout of the sources, the no_std builds (bare
# metal), the Rust tests, the C program of the C interface, then the Python package (built and
# installed into the virtual environment .venv, created when absent; $PYLANDER_VENV chooses
# another) and its tests. docs/testing.md says what each stage checks and why it is built so.
#
#   bash scripts/test.sh          the default tier (what CI runs)
#   bash scripts/test.sh --slow   the default tier and the slow tier: the Rust tests marked
#                                 #[ignore] (with their reason) and the pytest tests marked slow
#
# Each stage prints `== name` and `-- name: N s (C s CPU)`, its wall time and the CPU time of
# its processes; a table of the stage times ends the output (also when a stage fails).
set -euo pipefail
cd "$(dirname "$0")/.."

SLOW=0
for arg in "$@"; do
    case "$arg" in
    --slow) SLOW=1 ;;
    -h | --help)
        sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'
        exit 0
        ;;
    *)
        echo "scripts/test.sh: unknown argument \`$arg\` (expected --slow or --help)" >&2
        exit 2
        ;;
    esac
done

VENV="${PYLANDER_VENV:-.venv}"
PY="$VENV/bin/python"
TARGET_DIR="${CARGO_TARGET_DIR:-target}"
case "$TARGET_DIR" in
/*) ;;
*) TARGET_DIR="$PWD/$TARGET_DIR" ;;
esac
# Property tests draw the same cases on every machine and every run (saved failures in
# tests/*.proptest-regressions are replayed first); scripts/soak.sh explores fresh seeds.
export PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261212}"

STAGE_NAMES=()
STAGE_TIMES=()
STAGE_CPU=()
CURRENT=""
START=$SECONDS

summary() {
    local status=$?
    [ "${#STAGE_NAMES[@]}" -gt 0 ] || [ -n "$CURRENT" ] || return "$status"
    echo
    echo "== stage times"
    local i
    printf '%8s  %8s  %s\n' "wall" "CPU" "stage"
    for i in "${!STAGE_NAMES[@]}"; do
        printf '%6d s  %6d s  %s\n' "${STAGE_TIMES[$i]}" "${STAGE_CPU[$i]}" "${STAGE_NAMES[$i]}"
    done
    if [ -n "$CURRENT" ]; then
        printf '%8s  %8s  %s (FAILED, exit %d)\n' "" "" "$CURRENT" "$status"
    fi
    read_cpu
    rm -f "$TIMES_FILE"
    printf '%6d s  %6d s  total\n' "$((SECONDS - START))" "$CPU_NOW"
    return "$status"
}
trap summary EXIT

# CPU_NOW: the CPU seconds (user + system) of this shell's finished child processes so far (the
# second line of the builtin `times`, which must run in this shell, not in a subshell).
TIMES_FILE="$(mktemp)"
CPU_NOW=0
read_cpu() {
    times >"$TIMES_FILE"
    CPU_NOW=$(awk 'NR == 2 { t = 0; for (i = 1; i <= 2; i++) { split($i, a, "m"); t += a[1] * 60 + a[2] }
        printf "%d", t }' "$TIMES_FILE")
}

# stage NAME COMMAND...: runs COMMAND as a stage; its failure ends the script (set -e).
stage() {
    local name="$1" t0=$SECONDS c0
    read_cpu
    c0=$CPU_NOW
    shift
    echo "== $name"
    CURRENT="$name"
    "$@"
    CURRENT=""
    read_cpu
    local wall=$((SECONDS - t0)) cpu=$((CPU_NOW - c0))
    echo "-- $name: $wall s ($cpu s CPU)"
    STAGE_NAMES+=("$name")
    STAGE_TIMES+=("$wall")
    STAGE_CPU+=("$cpu")
}

BARE_METAL=thumbv7em-none-eabihf
bare_metal() {
    if [ ! -d "$(rustc --print sysroot)/lib/rustlib/$BARE_METAL" ]; then
        echo "the Rust target $BARE_METAL is not installed: rustup target add $BARE_METAL" >&2
        return 1
    fi
    cargo check -p gnc-core --no-default-features --target "$BARE_METAL"
    cargo check -p gnc-core --no-default-features --features serde --target "$BARE_METAL"
}

IGNORED=()
[ "$SLOW" = 1 ] && IGNORED=(--include-ignored)

without_parquet() {
    cargo clippy -p lander-sim --lib --bins -- -D warnings
}

venv() {
    if ! { [ -x "$PY" ] && "$PY" -c 'import sys; assert sys.prefix != sys.base_prefix' >/dev/null 2>&1 &&
        "$PY" -m pip --version >/dev/null 2>&1; }; then
        python3 -m venv --clear "$VENV" || {
            echo "cannot create the virtual environment $VENV with \`python3 -m venv\`" \
                "(on Debian/Ubuntu: apt-get install python3-venv)" >&2
            return 1
        }
        "$PY" -m pip install -q --upgrade pip
    fi
    "$PY" -m pip install -q "maturin>=1.9.4,<2"
}

MARKERS=(-m "not slow")
[ "$SLOW" = 1 ] && MARKERS=()

stage "cargo fmt --check" cargo fmt --all --check
stage "layout of the sources (files within 900 lines, no import circle)" python3 scripts/check_layout.py
stage "cargo clippy (workspace, all targets, lander-sim/parquet)" \
    cargo clippy --workspace --all-targets --features lander-sim/parquet -- -D warnings
stage "gnc-core on bare metal ($BARE_METAL: Cortex-M4F/M7), without and with serde" bare_metal
stage "lander-sim without parquet (clippy: the library and the binary)" without_parquet
stage "cargo test (lander-sim/parquet)" \
    cargo test --workspace --exclude pylander --exclude lunar-benches --features lander-sim/parquet -- "${IGNORED[@]}"
stage "C interface: examples/c/replay.c against libgnc_core_c.a" bash examples/c/build.sh
stage "C interface under AddressSanitizer, UndefinedBehaviorSanitizer and valgrind" bash scripts/check_c.sh
export PYLANDER_MONTECARLO="$TARGET_DIR/debug/montecarlo"
stage "python virtual environment ($VENV)" venv
python_package() {
    MATURIN_PEP517_ARGS="--profile python-test" "$PY" -m pip install -q ".[test]"
}
stage "python package (maturin, profile python-test)" python_package
stage "pytest${MARKERS:+ -m \"not slow\"}" "$PY" -m pytest -q "${MARKERS[@]}" tests
