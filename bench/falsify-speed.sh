#!/usr/bin/env bash
# The falsification speed target of docs/requirements.md: 2 000 evaluations of the 5-s paper
# scenario at dt = 1e-3 (rows every step, the Monte Carlo specification, stop_at_falsified =
# false), the whole `rsmc falsify` command, by uniform random, CMA-ES at its default population
# and CMA-ES at population 64. Each configuration runs REPEATS times per binary, alternating
# the binaries (side by side in one sitting); prints the fastest and the median wall time.
# Usage: bench/falsify-speed.sh [REPEATS] [RSMC_A] [RSMC_B]
#   (default 5, target/release/rsmc; give a second binary to compare two builds)
set -euo pipefail
cd "$(dirname "$0")/.."
repeats=${1:-5}
bins=("${2:-target/release/rsmc}")
[ -n "${3:-}" ] && bins+=("$3")
# Ctrl-C and SIGTERM end the run at once, its scratch removed (bench/lib.sh)
source bench/lib.sh
work=$(mktemp -d)
scratch "$work"
configs=("random 0" "cmaes 0" "cmaes 64")
for c in "${configs[@]}"; do
  read -r method pop <<<"$c"
  sed -e "s#^scenario = \"../../#scenario = \"$PWD/#" -e "s/^method = .*/method = \"$method\"/" \
      -e "s/^seed = .*/seed = 1\nstop_at_falsified = false\npopulation = $pop/" \
      studies/falsify/falsify-rsmc.toml > "$work/$method-$pop.toml"
done
echo "| configuration | binary | fastest (s) | median (s) |"
echo "|---|---|---|---|"
for c in "${configs[@]}"; do
  read -r method pop <<<"$c"
  declare -A times=()
  for _ in $(seq "$repeats"); do
    for b in "${bins[@]}"; do
      s=$(date +%s.%N)
      run "$b" falsify "$work/$method-$pop.toml" --out "$work/out" --force > /dev/null
      times[$b]+="$(python3 -c "import time; print(time.time() - $s)") "
    done
  done
  for b in "${bins[@]}"; do
    python3 -c "
import statistics; v = [float(x) for x in '${times[$b]}'.split()]
name = '$method' + (' (population $pop)' if '$pop' != '0' else ' (default population)' if '$method' == 'cmaes' else '')
print(f'| {name} | $b | {min(v):.2f} | {statistics.median(v):.2f} |')"
  done
  unset times
done
