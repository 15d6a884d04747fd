#!/usr/bin/env bash
# Instructions per controller update and per closed-loop RK4 step, counted by
# `valgrind --tool=callgrind` (repeatable on a noisy machine: it counts, it does not time).
# Each count is (run with N updates − run with 0 updates) / N, so start-up is excluded.
# rsmc-core is built as for firmware (libm maths); `--std` counts the PC build (glibc maths).
set -euo pipefail
cd "$(dirname "$0")/instructions"
features=()
label="libm (firmware build)"
if [ "${1:-}" = "--std" ]; then features=(--features std); label="glibc (std build)"; fi
command -v valgrind >/dev/null || { echo "valgrind is needed (apt-get install valgrind)"; exit 1; }
cargo build --release -q "${features[@]}"
bin=target/release/rsmc-instructions
n=10000
count() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 | awk '/Collected/ {print $4}'; }
echo "instructions per call, x86-64, maths: $label"
for kind in f32-euler f64-euler f32-rk4 f64-rk4 loop-f64; do
  a=$(count "$kind" 0); b=$(count "$kind" "$n")
  printf "  %-10s %6d\n" "$kind" $(( (b - a) / n ))
done
