#!/usr/bin/env bash
# The C interface under the memory checkers: examples/c/replay.c (the flat-guidance vectors and
# the replay of the committed flight-software logs) linked against libgnc_core_c.a, the static
# library that examples/c/build.sh builds (debug profile), is
#   1. compiled with AddressSanitizer and UndefinedBehaviorSanitizer (every report fatal) and run;
#   2. compiled without them and run under valgrind memcheck (--leak-check=full);
# each must exit 0 with no report. Then examples/c/faults.c, a program with known defects, is
# built and run the same ways and each run must fail with its defect's report: checks that can
# fail. Run from anywhere; writes under $CARGO_TARGET_DIR/c (default target/c).
set -euo pipefail
cd "$(dirname "$0")/.."

CC="${CC:-cc}"
TARGET_DIR="${CARGO_TARGET_DIR:-target}"
OUT="$TARGET_DIR/c"
LIB="$TARGET_DIR/debug/libgnc_core_c.a"
SAN=(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
CFLAGS=(-std=c11 -g -Wall -Wextra -Wpedantic -Werror -I crates/gnc-core-c/include)
LIBS=(-lpthread -ldl -lm)
VALGRIND=(valgrind --tool=memcheck --error-exitcode=1 --leak-check=full --quiet)
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

command -v "$CC" >/dev/null 2>&1 || { echo "check_c: no C compiler \`$CC\` (apt-get install gcc)" >&2; exit 1; }
command -v valgrind >/dev/null 2>&1 || { echo "check_c: valgrind is not installed (apt-get install valgrind)" >&2; exit 1; }
mkdir -p "$OUT"
cargo build -q -p gnc-core-c

echo "-- replay.c with -fsanitize=address,undefined"
"$CC" "${CFLAGS[@]}" -O1 "${SAN[@]}" examples/c/replay.c "$LIB" "${LIBS[@]}" -o "$OUT/replay-asan"
"$OUT/replay-asan"

echo "-- replay.c under valgrind memcheck"
"$CC" "${CFLAGS[@]}" -O0 examples/c/replay.c "$LIB" "${LIBS[@]}" -o "$OUT/replay-memcheck"
"${VALGRIND[@]}" "$OUT/replay-memcheck"

# Runs "$@" expecting a non-zero exit and `report` in its standard error.
expect_failure() {
    local report="$1"
    shift
    local log="$OUT/faults.log"
    if "$@" >/dev/null 2>"$log"; then
        echo "check_c: \`$*\` exited 0: its defect was not reported" >&2
        exit 1
    fi
    if ! grep -q -- "$report" "$log"; then
        echo "check_c: \`$*\` failed without the report \`$report\`:" >&2
        cat "$log" >&2
        exit 1
    fi
    echo "   $* -> $report (as it must)"
}

echo "-- negative test: examples/c/faults.c must fail under the same checks"
"$CC" "${CFLAGS[@]}" -O1 "${SAN[@]}" examples/c/faults.c -o "$OUT/faults-asan"
"$CC" "${CFLAGS[@]}" -O0 examples/c/faults.c -o "$OUT/faults-memcheck"
expect_failure "heap-buffer-overflow" "$OUT/faults-asan" heap-read
expect_failure "signed integer overflow" "$OUT/faults-asan" overflow
expect_failure "detected memory leaks" "$OUT/faults-asan" leak
expect_failure "Invalid read of size 4" "${VALGRIND[@]}" "$OUT/faults-memcheck" heap-read
expect_failure "definitely lost" "${VALGRIND[@]}" "$OUT/faults-memcheck" leak
echo "check_c: replay.c clean under ASan+UBSan and memcheck; the known defects were reported"
