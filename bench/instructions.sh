#!/usr/bin/env bash
# Instructions per controller update and per closed-loop RK4 step, counted by
# `valgrind --tool=callgrind` (repeatable on a noisy machine: it counts, it does not time).
# Each count is (run with N updates − run with 0 updates) / N, so start-up is excluded.
# rsmc-core is built as for firmware (libm maths); `--std` counts the PC build (glibc maths).
set -euo pipefail
cd "$(dirname "$0")/instructions"
# Ctrl-C and SIGTERM end the run at once (../lib.sh)
source ../lib.sh
out=$(mktemp)
scratch "$out"
features=()
label="libm (firmware build)"
if [ "${1:-}" = "--std" ]; then features=(--features std); label="glibc (std build)"; fi
command -v valgrind >/dev/null || { echo "valgrind is needed (apt-get install valgrind)"; exit 1; }
run cargo build --release -q "${features[@]}"
bin=target/release/rsmc-instructions
n=10000
# the instructions of one run, into $got
count() {
  run valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" > "$out" 2>&1
  got=$(awk '/Collected/ {print $4}' "$out")
}
echo "instructions per call, x86-64, maths: $label"
for kind in f32-euler f64-euler f32-rk4 f64-rk4 loop-f64; do
  count "$kind" 0; a=$got
  count "$kind" "$n"; b=$got
  printf "  %-10s %6d\n" "$kind" $(( (b - a) / n ))
done
