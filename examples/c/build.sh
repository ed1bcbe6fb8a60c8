#!/usr/bin/env bash
# Builds the static library of gnc-core's C interface (debug), compiles examples/c/replay.c
# against it with the system C compiler and runs it from the repository root: the five
# flat-guidance vectors and the replay of the committed logs, bit for bit (the site log also
# with refused calls injected), then `replay LOG` on one log given. Exits non-zero on any
# failure.
set -euo pipefail
cd "$(dirname "$0")/../.."

CC="${CC:-cc}"
TARGET_DIR="${CARGO_TARGET_DIR:-target}"
cargo build -q -p gnc-core-c
mkdir -p "$TARGET_DIR/c"
"$CC" -std=c11 -O2 -Wall -Wextra -Wpedantic -Werror \
    -I crates/gnc-core-c/include \
    examples/c/replay.c "$TARGET_DIR/debug/libgnc_core_c.a" \
    -lpthread -ldl -lm \
    -o "$TARGET_DIR/c/replay"
"$TARGET_DIR/c/replay"
# The log given on the command line is the one replayed; a log it cannot open fails, an option
# it does not take is refused (exit 2).
one="$("$TARGET_DIR/c/replay" tests/data/fsw_log_7.csv)"
grep -q "^replay tests/data/fsw_log_7.csv: .* 0 differ$" <<<"$one" ||
    { echo "build.sh: replay tests/data/fsw_log_7.csv did not replay that log:" >&2; echo "$one" >&2; exit 1; }
status=0
"$TARGET_DIR/c/replay" "$TARGET_DIR/c/no-such-log.csv" >/dev/null 2>&1 || status=$?
[ "$status" = 1 ] || { echo "build.sh: replay of a missing log exited $status, not 1" >&2; exit 1; }
status=0
"$TARGET_DIR/c/replay" --all >/dev/null 2>&1 || status=$?
[ "$status" = 2 ] || { echo "build.sh: replay --all exited $status, not 2" >&2; exit 1; }
echo "replay LOG: replays the log given; a missing log exits 1, an option 2"
