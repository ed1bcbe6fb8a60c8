#!/usr/bin/env bash
# Property-test soak: every proptest property with many more cases than the suite runs, from a
# fresh random seed each time (no PROPTEST_RNG_SEED). A failure is saved by proptest into
# crates/*/tests/*.proptest-regressions: commit that file, and the suite replays the case.
#   bash scripts/soak.sh [cases]      (default 100000; the descent property uses cases / 100, the
#   fuzzing of the configuration and log readers cases / 10, of the command line cases / 1000,
#   of the Python bindings (tests/test_fuzz.py) cases / 20 examples)
set -euo pipefail
cd "$(dirname "$0")/.."
cases="${1:-100000}"
unset PROPTEST_RNG_SEED
PROPTEST_CASES="$cases" cargo test -p gnc-core --test flat_guidance
PROPTEST_CASES="$((cases / 100))" cargo test -p lander-sim --test robustness
PROPTEST_CASES="$((cases / 10))" cargo test -p lander-sim --test fuzz -- --skip any_command_line
PROPTEST_CASES="$((cases / 1000 + 1))" cargo test -p lander-sim --test fuzz any_command_line
# The bindings' fuzzing (hypothesis), fresh examples, when the package is installed in the venv.
if [ -x "${PYLANDER_VENV:-.venv}/bin/python" ]; then
    PYLANDER_FUZZ_EXAMPLES="$((cases / 20 + 1))" "${PYLANDER_VENV:-.venv}/bin/python" -m pytest -q tests/test_fuzz.py
fi
