#!/usr/bin/env bash
# The falsification study of docs/requirements.md section 5: each preset of studies/falsify/
# falsified against the Monte Carlo specification by CMA-ES (with restarts) and by uniform
# random search, 10 seeds each, budget 2000; prints a markdown table of how many seeds
# falsified, the median evaluations to the first counterexample, and the lowest robustness.
# Usage: bench/falsify-study.sh [SEEDS] (default 10); needs a release build (cargo build --release).
set -euo pipefail
cd "$(dirname "$0")/.."
seeds=${1:-10}
rsmc=target/release/rsmc
# Ctrl-C and SIGTERM end the run at once, its scratch removed (bench/lib.sh)
source bench/lib.sh
work=$(mktemp -d)
scratch "$work"
echo "| preset | method | falsified (seeds) | median evaluations | evaluations (each seed) | lowest ρ | time (s) |"
echo "|---|---|---|---|---|---|---|"
for preset in rsmc smc pid robust; do
  for method in cmaes random; do
    evals=(); lowest=""; n=0; start=$(date +%s.%N)
    for seed in $(seq 1 "$seeds"); do
      f="$work/$preset-$method-$seed.toml"
      sed -e "s#^scenario = \"../../#scenario = \"$PWD/#" -e "s/^method = .*/method = \"$method\"/" \
          -e "s/^seed = .*/seed = $seed/" "studies/falsify/falsify-$preset.toml" > "$f"
      run "$rsmc" falsify "$f" --out "$work/out" --force > /dev/null
      read -r after rho < <(python3 -c "
import json; s = json.load(open('$work/out/summary.json'))
print(s['falsified_after'] if s['falsified_after'] is not None else '-', s['lowest_rho'])")
      evals+=("$after"); [ "$after" != "-" ] && n=$((n + 1))
      lowest=$(python3 -c "print(min([x for x in ['$lowest', '$rho'] if x], key=float))")
    done
    t=$(python3 -c "import time; print(f'{time.time() - $start:.1f}')")
    median=$(python3 -c "
import statistics; v = [int(x) for x in '${evals[*]}'.split() if x != '-']
print(statistics.median(v) if len(v) == $seeds else '—')")
    echo "| $preset | $method | $n / $seeds | $median | ${evals[*]} | $lowest | $t |"
  done
done
