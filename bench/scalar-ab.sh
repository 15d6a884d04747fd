#!/usr/bin/env bash
# The scalar engine at another revision against the working tree, side by side
# (docs/performance.md, the scalar engine's sections): builds `time_scenario` from REV (its
# files taken with `git archive` into a target directory of its own under target/, kept with
# their build for the next run) and from the working tree as the workspace builds it, counts
# each scenario's instructions a step for both (callgrind, the whole run over its steps, when
# valgrind is installed), then runs `time_scenario SCENARIO 15` of the two in turn for ROUNDS
# rounds and prints, for each scenario, the median of the rounds' ratios of minima (working
# tree / REV) with its quartiles, and in how many rounds the working tree was faster. A
# round's minimum of 15 repeats is what a shared host's bursts disturb least; the two builds
# alternate so that a slow minute slows both.
# Usage: [ROUNDS=16] bench/scalar-ab.sh REV [SCENARIO...]   (default: scenarios/paper-step.toml)
#   e.g. bench/scalar-ab.sh HEAD~1 scenarios/paper-step.toml scenarios/paper-sine.toml
set -euo pipefail
cd "$(dirname "$0")/.."
# Ctrl-C and SIGTERM end the run at once, its scratch removed (bench/lib.sh)
source bench/lib.sh
usage="usage: [ROUNDS=16] bench/scalar-ab.sh REV [SCENARIO...]"
rev=${1:-}
[ -n "$rev" ] || { echo "$usage" >&2; exit 2; }
shift
scenarios=("$@")
[ ${#scenarios[@]} -gt 0 ] || scenarios=(scenarios/paper-step.toml)
rounds=${ROUNDS:-16}
whole_count ROUNDS "$rounds"
sha=$(git rev-parse --verify --quiet "$rev^{commit}") ||
  { echo "scalar-ab.sh: REV must name a commit of this repository, got '$rev'" >&2; exit 2; }
for f in "${scenarios[@]}"; do
  [ -f "$f" ] || { echo "scalar-ab.sh: scenario file '$f' does not exist" >&2; exit 2; }
done
tmp=$(mktemp -d)
scratch "$tmp"

# REV's files, extracted once and kept with its build: extracted anew, their times would make
# cargo rebuild them every run
dir=$PWD/target/ab-${sha:0:12}
echo "== building time_scenario: $rev (${sha:0:12}, in ${dir#"$PWD"/}) and the working tree"
if [ ! -f "$dir/src/.complete" ]; then
  rm -rf "$dir/src"
  mkdir -p "$dir/src"
  git archive "$sha" | tar -x -C "$dir/src"
  touch "$dir/src/.complete"
fi
CARGO_TARGET_DIR="$dir" run cargo build --release -q --manifest-path "$dir/src/Cargo.toml" \
  -p rsmc-sim --example time_scenario
run cargo build --release -q -p rsmc-sim --example time_scenario
a=$dir/release/examples/time_scenario
b=target/release/examples/time_scenario

if command -v valgrind > /dev/null; then
  echo "== instructions a step (callgrind, the whole run over its steps)"
  for f in "${scenarios[@]}"; do
    # the working tree's first: its JSON has the run's steps (an older build's may not)
    for which in tree rev; do
      bin=$b
      [ "$which" = rev ] && bin=$a
      run valgrind --tool=callgrind --callgrind-out-file="$tmp/cg" "$bin" "$f" 1 \
        > "$tmp/out" 2> "$tmp/vg"
      [ "$which" = tree ] &&
        n=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["steps"])' "$tmp/out")
      ir=$(sed -n 's/.*I *refs: *//p' "$tmp/vg" | tr -d ,)
      printf '   %-34s %-5s %8.0f\n' "$f" "$which" "$(awk -v i="$ir" -v n="$n" 'BEGIN { print i / n }')"
    done
  done
fi

min_of() { python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["min_s"])' "$1"; }
echo "== time_scenario SCENARIO 15, $rounds rounds, the two builds in turn"
for f in "${scenarios[@]}"; do
  : > "$tmp/ratios"
  for i in $(seq "$rounds"); do
    run "$a" "$f" 15 > "$tmp/a"
    run "$b" "$f" 15 > "$tmp/b"
    awk -v x="$(min_of "$tmp/a")" -v y="$(min_of "$tmp/b")" \
      'BEGIN { printf "%.4f %.6f %.6f\n", y / x, x, y }' >> "$tmp/ratios"
  done
  sort -g "$tmp/ratios" | awk -v f="$f" -v r="$rev" '{ v[NR] = $1; if (NR == 1 || $2 < ba) ba = $2;
      if (NR == 1 || $3 < bb) bb = $3; if ($1 < 1) w++ } END {
    printf "%s: working tree / %s: median %.3f (quartiles %.3f-%.3f, %d rounds; faster in %d); best %.2f ms against %.2f ms\n",
      f, r, v[int((NR + 1) / 2)], v[int((NR + 3) / 4)], v[int((3 * NR + 3) / 4)], NR, w, bb * 1e3, ba * 1e3 }'
done
