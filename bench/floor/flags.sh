#!/usr/bin/env bash
# The batched kernel built with extra compiler flags against the default build, side by side
# (docs/performance.md, "The compiler's own choices"): the code generator's options — LLVM's
# loop interleaving, its instruction scheduler, its register allocator — change the kernel's
# instructions without changing its operations, so the bits stay and only the speed can move.
# Builds `batch_speed` once as the workspace builds it and once with FLAGS added to RUSTFLAGS
# (in a target directory of its own, so the default build is not invalidated), counts the
# step's instructions of both (callgrind, the AVX2 copy, when valgrind is installed), then
# alternates `batch_speed 1000 ISA --f64|--f32` of the two for PAIRS pairs, on the host's
# widest copy, and prints the median ratio flags / default with its quartiles.
# Usage: [PAIRS=12] bench/floor/flags.sh FLAGS [f64|f32]
#   e.g. bench/floor/flags.sh "-C llvm-args=-force-vector-interleave=2" f64
set -euo pipefail
cd "$(dirname "$0")/../.."
# Ctrl-C and SIGTERM end the run at once, its scratch removed (bench/lib.sh)
source bench/lib.sh
flags=${1:-}
precision=${2:-f64}
pairs=${PAIRS:-12}
[ -n "$flags" ] || { echo "usage: [PAIRS=12] bench/floor/flags.sh FLAGS [f64|f32]" >&2; exit 2; }
case "$precision" in
f64 | f32) ;;
*) echo "flags.sh: the precision must be f64 or f32, got '$precision'" >&2; exit 2 ;;
esac
whole_count PAIRS "$pairs"
tmp=$(mktemp -d)
scratch "$tmp"

isa=$(widest_isa)
dir=target/flags-$(printf '%s' "$flags" | cksum | cut -d' ' -f1)
# with --target named, RUSTFLAGS reach the target's code only, not the build scripts and
# proc-macros (which release builds compile unoptimised, where some LLVM options are refused)
host=$(rustc -vV | sed -n 's/^host: //p')
echo "== building batch_speed: the default build, and with RUSTFLAGS += $flags (in $dir)"
run cargo build --release -q -p rsmc-sim --example batch_speed
RUSTFLAGS="${RUSTFLAGS:-} $flags" CARGO_TARGET_DIR="$dir" \
  run cargo build --release -q -p rsmc-sim --example batch_speed --target "$host"
a=target/release/examples/batch_speed
b=$dir/$host/release/examples/batch_speed

if command -v valgrind > /dev/null; then
  echo "== the step's instructions per trajectory-step ($precision lanes, AVX2 copy, callgrind)"
  for which in default flags; do
    bin=$a
    [ "$which" = flags ] && bin=$b
    run valgrind --tool=callgrind --dump-instr=yes --compress-pos=no --compress-strings=no \
      --callgrind-out-file="$tmp/cg" "$bin" 64 avx2 "--$precision" > /dev/null 2>&1
    run python3 bench/floor/fp_count.py "$tmp/cg" "$bin" 320000 > "$tmp/count"
    printf '%-8s %s; %s\n' "$which" "$(awk '/^step /{ print $(NF-3); exit }' "$tmp/count") instructions" \
      "$(grep -m1 'memory:' "$tmp/count" | sed 's/^ *memory: //')"
  done
fi

ns() { awk '/ns per trajectory-step/ { for (i = 1; i <= NF; i++) if ($i == "ns") { print $(i - 1); exit } }' "$1"; }
echo "== batch_speed 1000 $isa --$precision, $pairs pairs alternated (default, flags)"
: > "$tmp/ratios"
for i in $(seq "$pairs"); do
  run "$a" 1000 "$isa" "--$precision" > "$tmp/a"
  run "$b" 1000 "$isa" "--$precision" > "$tmp/b"
  x=$(ns "$tmp/a")
  y=$(ns "$tmp/b")
  echo "   pair $i: $x ns, $y ns"
  awk -v x="$x" -v y="$y" 'BEGIN { printf "%.4f\n", y / x }' >> "$tmp/ratios"
done
sort -g "$tmp/ratios" | awk -v f="$flags" '{ v[NR] = $1 } END {
  printf "flags / default: median %.3f (quartiles %.3f-%.3f, %d pairs; below 1 the flags are faster)\n",
    v[int((NR + 1) / 2)], v[int((NR + 3) / 4)], v[int((3 * NR + 3) / 4)], NR }'
