#!/usr/bin/env bash
# Builds the static library of gnc-core's C interface (debug), compiles examples/c/replay.c
# against it with the system C compiler and runs it from the repository root: the five
# flat-guidance vectors and the replay of tests/data/fsw_log_7.csv, bit for bit. Exits with the
# program's status.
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
