#!/usr/bin/env bash
# The batched kernel's floor (docs/performance.md, "The floor"): executed instructions per
# trajectory-step by kind, counted by callgrind (it counts, it does not time: repeatable on a
# noisy machine) and classified by their mnemonics from objdump, for f64 lanes and for f32
# lanes; then this CPU's f64 vector add/mul throughput (`fp_peak`), timed. Valgrind has no
# AVX-512, so the count is of the AVX2 path.
# Last, the step's own instruction mix at its no-dependency rate (`fp_peak`), in a short loop
# and in one about as large as the step's hot code (which fp_count.py prints), and laid out as
# the f64 step runs its code (a straight-line part once, short loops many times): the floors at
# the counted instructions, and ROUNDS rounds of that mix alternated with `batch_speed 1000 avx2`,
# so that the step's share of the mix's rate is read from runs minutes apart on a host whose
# speed drifts.
# Usage: [ROUNDS=5] bench/floor/count.sh [SAMPLES [SCENARIO.toml]]
#   SAMPLES: default 64, two wide batches of 5 000 steps each; SCENARIO: default the paper's step
set -euo pipefail
cd "$(dirname "$0")/../.."
command -v valgrind >/dev/null || { echo "valgrind is needed (apt-get install valgrind)"; exit 1; }
n=${1:-64}
scenario=${2:-}
# Ctrl-C and SIGTERM end the run at once, its scratch removed (bench/lib.sh)
source bench/lib.sh
out=$(mktemp)
scratch "$out" "$out.txt"
run cargo build --release -q -p rsmc-sim --example batch_speed --example fp_peak
declare -A step
for precision in f64 f32; do
  echo "== $precision lanes: batch_speed $n avx2 ${scenario:-(the paper step)}"
  run valgrind --tool=callgrind --dump-instr=yes --compress-pos=no --compress-strings=no \
    --callgrind-out-file="$out" target/release/examples/batch_speed "$n" avx2 $scenario \
    "--$precision" > /dev/null 2>&1
  run python3 bench/floor/fp_count.py "$out" target/release/examples/batch_speed $((n * 5000)) > "$out.txt"
  counted=$(cat "$out.txt")
  echo "$counted"
  step[$precision]=$(echo "$counted" | awk '/^step /{print $(NF-3); exit}')
done
# a node loop vectorised around the lane loop shows as gathers of stride L (a seventh of the
# step's time on AVX-512 once): count them in every copy of the kernel, statically, apart from
# the ones meant to be there — the PCG noise's ziggurat table lookups (sim/pcg.rs)
bin=target/release/examples/batch_speed
model=0
table=0
while read -r addr size _ _; do
  end=$(printf '0x%x' $((0x$addr + 0x$size)))
  while read -r at; do
    if addr2line -e "$bin" -i "0x$at" | grep -q 'sim/pcg.rs'; then
      table=$((table + 1))
    else
      model=$((model + 1))
    fi
  done < <(objdump -d --no-show-raw-insn "$bin" --start-address=0x"$addr" --stop-address="$end" |
    grep -E 'v(p)?(gather|scatter)' | awk -F: '{gsub(/ /, "", $1); print $1}')
done < <(nm -S --demangle "$bin" | grep -E 'rsmc_sim::batch::run_(avx512|avx2)$')
echo "gathers and scatters in the kernels' AVX2 and AVX-512 copies: $model in the model," \
  "$table in the noise's table lookups"
run target/release/examples/fp_peak > "$out.txt"
peak=$(cat "$out.txt")
echo "$peak"
# the step's instructions at the rate of its own mix with no dependencies: the floor at the
# present instruction count (docs/performance.md, "The floor at the step's instruction count")
mix=$(echo "$peak" | awk '/^step.s mix  :/{print $4; exit}')
# and at the rate of the same mix in a loop about as large as the step's hot code (above): the
# floor once the front end fetches and decodes it anew each time round (docs/performance.md,
# "The step's code and the front end")
wide=$(echo "$peak" | awk '/^step.s mix at the step.s code size/{print $8; exit}')
# and laid out as the f64 step runs its code (its straight-line part once a round, its lane
# loops 8 times): the floor where the front end decodes the straight-line part anew each round
# and replays the loops (docs/performance.md, "The step's code laid out as it runs")
shaped=$(echo "$peak" | awk '/^step.s mix as the step runs it, 40 blocks/{print $(NF-3); exit}')
for precision in f64 f32; do
  awk -v i="${step[$precision]}" -v r="$mix" -v w="$wide" -v p="$precision" 'BEGIN {
    printf "%s lanes: %d instructions per trajectory-step at %.2f per ns = %.0f ns per trajectory-step; at the step'"'"'s code size, %.2f per ns = %.0f ns\n", p, i, r, i / r, w, i / w }'
done
awk -v i="${step[f64]}" -v s="$shaped" 'BEGIN {
  printf "f64 lanes, laid out as the step runs it: %.2f per ns = %.0f ns per trajectory-step\n", s, i / s }'
# the step's rate as a share of the mix's (short loop, at the step's code size, laid out as the
# f64 step), the two alternated
rounds=${ROUNDS:-5}
shares=()
for r in $(seq "$rounds"); do
  run target/release/examples/fp_peak > "$out.txt"
  m=$(awk '/^step.s mix  :/{print $4; exit}' "$out.txt")
  w=$(awk '/^step.s mix at the step.s code size/{print $8; exit}' "$out.txt")
  s=$(awk '/^step.s mix as the step runs it, 40 blocks/{print $(NF-3); exit}' "$out.txt")
  run target/release/examples/batch_speed 1000 avx2 $scenario > "$out.txt"
  t=$(cat "$out.txt")
  t64=$(echo "$t" | awk '/^batched/{print $3; exit}')
  t32=$(echo "$t" | awk '/^f32/{print $3; exit}')
  awk -v m="$m" -v w="$w" -v s="$s" -v a="$t64" -v b="$t32" -v i="${step[f64]}" -v j="${step[f32]}" -v r="$r" 'BEGIN {
    printf "round %d: mix %.2f per ns (%.2f at the step'"'"'s code size, %.2f laid out as the f64 step); f64 %.1f ns, %.2f of the mix'"'"'s rate (%.2f, %.2f); f32 %.1f ns, %.2f (%.2f)\n",
      r, m, w, s, a, i / a / m, i / a / w, i / a / s, b, j / b / m, j / b / w }'
  shares+=("$(awk -v m="$m" -v w="$w" -v s="$s" -v a="$t64" -v b="$t32" -v i="${step[f64]}" -v j="${step[f32]}" \
    'BEGIN { printf "%.4f %.4f %.4f %.4f %.4f", i / a / m, j / b / m, i / a / w, j / b / w, i / a / s }')")
done
# medians over the rounds (a round where something else shared the core is an outlier either way)
if [ "$rounds" -gt 0 ]; then
  median() { printf '%s\n' "${shares[@]}" | awk -v c="$1" '{ print $c }' | sort -g |
    awk '{ v[NR] = $1 } END { printf "%.2f", v[int((NR + 1) / 2)] }'; }
  echo "the step's share of its mix's rate, median of $rounds rounds: f64 $(median 1), f32 $(median 2);" \
    "of the mix's at the step's code size: f64 $(median 3), f32 $(median 4);" \
    "of the mix's laid out as the f64 step: f64 $(median 5)"
fi
