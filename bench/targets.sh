#!/usr/bin/env bash
# Issue 24's targets, measured in one run on this host and printed beside them
# (docs/performance.md, "Where it stands"): the batched kernel in f64 and f32 lanes, the four
# Monte Carlo commands whole, the scalar 10-s paper run, and the Python peers of the batch.
# The study commands are run in turn, A B C D A B C D …, so that a host whose speed drifts
# slows each of them alike; each figure is the median of its runs.
# Usage: [PEERS=0] bench/targets.sh [RUNS]
#   RUNS: runs of each measurement, default 5 (at least 1);
#   PEERS=0: leave out numba and JAX (bench/compare/run-batch.sh, ~3 min and a venv)
set -euo pipefail
cd "$(dirname "$0")/.."
# Ctrl-C and SIGTERM end the run at once, its scratch removed (bench/lib.sh)
source bench/lib.sh
runs=${1:-5}
whole_count RUNS "$runs"
tmp=$(mktemp -d)
scratch "$tmp"

isa=$(widest_isa)
echo "== building (release)"
run cargo build --release -q -p rsmc-cli --bin rsmc
run cargo build --release -q -p rsmc-sim --example batch_speed --example time_scenario
bin=target/release

median() { sort -g | awk '{ v[NR] = $1 } END { if (NR) printf "%.3g", v[int((NR + 1) / 2)] }'; }
range() { sort -g | awk 'NR == 1 { lo = $1 } { hi = $1 } END { if (NR) printf "%.3g-%.3g", lo, hi }'; }
seconds() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f\n", (b - a) / 1e9 }'; }

echo "== the batched kernel, one thread ($isa copy, batch_speed 2000), $runs runs"
for p in f64 f32; do
  : > "$tmp/kernel-$p"
done
for _ in $(seq "$runs"); do
  for p in f64 f32; do
    run "$bin/examples/batch_speed" 2000 "$isa" "--$p" > "$tmp/out"
    awk '/ns per trajectory-step/ { for (i = 1; i <= NF; i++) if ($i == "ns") { print $(i - 1); exit } }' \
      "$tmp/out" >> "$tmp/kernel-$p"
  done
done

# the target is stated for two cores: two threads, whatever this host has
export RAYON_NUM_THREADS=2
echo "== the whole Monte Carlo commands, 2 threads ($(nproc) cores here), 10 000 samples each, $runs runs"
# mc-rsmc in f32 lanes: the same study with one setting more, its scenario's path made absolute
sed -e "s#^scenario = \"\.\./#scenario = \"$PWD/#" \
  -e 's#^"simulation.metrics_tail" = 1.0$#&\n"simulation.precision" = "f32"#' \
  studies/mc-rsmc.toml > "$tmp/mc-rsmc-f32.toml"
grep -q '"simulation.precision" = "f32"' "$tmp/mc-rsmc-f32.toml" ||
  { echo "targets.sh: studies/mc-rsmc.toml no longer has the line the f32 copy is made from" >&2; exit 1; }
studies=(studies/mc-rsmc.toml "$tmp/mc-rsmc-f32.toml" studies/mc-smc.toml studies/mc-pid.toml)
names=(mc-rsmc mc-rsmc-f32 mc-smc mc-pid)
for n in "${names[@]}"; do
  : > "$tmp/wall-$n"
done
for r in $(seq "$runs"); do
  for i in "${!studies[@]}"; do
    n=${names[$i]}
    start=$(date +%s%N)
    run "$bin/rsmc" montecarlo "${studies[$i]}" --out "$tmp/out-$n" --force > /dev/null 2>&1 ||
      { echo "targets.sh: rsmc montecarlo ${studies[$i]} failed (run it alone to see why)" >&2; exit 1; }
    seconds "$start" "$(date +%s%N)" >> "$tmp/wall-$n"
  done
  echo "   round $r of $runs"
done

echo "== the scalar 10-s paper run (time_scenario, 31 repeats), $runs runs"
: > "$tmp/scalar"
for _ in $(seq "$runs"); do
  run "$bin/examples/time_scenario" scenarios/paper-step.toml 31 > "$tmp/out"
  sed -n 's/.*"median_s": \([0-9.e+-]*\),.*/\1/p' "$tmp/out" |
    awk '{ printf "%.2f\n", $1 * 1e3 }' >> "$tmp/scalar"
done

numba=
jax=
if [ "${PEERS:-1}" != 0 ]; then
  echo "== the Python peers (bench/compare/run-batch.sh 4096)"
  run bash bench/compare/run-batch.sh 4096 > "$tmp/peers" 2>&1 ||
    { cat "$tmp/peers" >&2; echo "targets.sh: run-batch.sh failed" >&2; exit 1; }
  numba=$(awk '/^numba/ { for (i = 1; i <= NF; i++) if ($i ~ /x$/) { print $i; exit } }' "$tmp/peers")
  jax=$(awk '/^JAX/ { for (i = 1; i <= NF; i++) if ($i ~ /x$/) { print $i; exit } }' "$tmp/peers")
fi

rsmc=$(median < "$tmp/wall-mc-rsmc")
echo
echo "issue 24's targets on this host ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $isa copy)"
printf '%-58s %-22s %s\n' "target" "median (range)" "met?"
row() { # label, file or value, unit, target test (awk expression on m), target text
  local m r
  m=$(median < "$2")
  r=$(range < "$2")
  printf '%-58s %-22s %s\n' "$1" "$m $3 ($r)" \
    "$(awk -v m="$m" "BEGIN { print ($4) ? \"met\" : \"not met\" }") ($5)"
}
row "kernel, f64 lanes, ns per trajectory-step" "$tmp/kernel-f64" ns "m <= 45" "≤ 45 on AVX-512"
row "kernel, f32 lanes, ns per trajectory-step" "$tmp/kernel-f32" ns "m <= 25" "≤ 25 on AVX-512"
row "whole mc-rsmc, 2 threads, s" "$tmp/wall-mc-rsmc" s "m <= 1.2" "≤ 1.2"
row "whole mc-rsmc in f32 lanes, 2 threads, s" "$tmp/wall-mc-rsmc-f32" s "m <= 1.2" "≤ 1.2"
row "whole mc-smc, 2 threads, s" "$tmp/wall-mc-smc" s "m <= 1.5 * $rsmc" "within 1.5× of mc-rsmc's $rsmc s"
row "whole mc-pid, 2 threads, s" "$tmp/wall-mc-pid" s "m <= 1.5 * $rsmc" "within 1.5× of mc-rsmc's $rsmc s"
row "scalar 10-s paper run, ms" "$tmp/scalar" ms "m <= 14" "≤ 14"
if [ -n "$numba$jax" ]; then
  printf '%-58s %-22s %s\n' "numba prange / JAX vmap time over rsmc's (one run)" "$numba / $jax" \
    "$(awk -v a="${numba%x}" -v b="${jax%x}" 'BEGIN { print (a >= 8 && b >= 30) ? "met" : "not met" }') (≥ 8× / ≥ 30×)"
fi
