#!/usr/bin/env bash
# Regenerates crates/rsmc-sim/tests/fixtures/step_info/: step responses recorded by `rsmc run`
# (t, q over the first 3 s at 1 kHz) and python-control's step_info of each. Installs
# python-control into tools/.venv. The Rust test step_info.rs compares rsmc's metrics with it.
set -euo pipefail
cd "$(dirname "$0")/.."
out=crates/rsmc-sim/tests/fixtures/step_info
mkdir -p "$out"
[ -x tools/.venv/bin/python ] || python3 -m venv tools/.venv
tools/.venv/bin/pip install -q control==0.10.1 numpy scipy
cargo build --release -q -p rsmc-cli
tmp=$(mktemp -d)
for s in paper-step paper-step-smc paper-step-m2 paper-step-noise; do
  ./target/release/rsmc run "scenarios/$s.toml" --out "$tmp/$s" --no-plots > /dev/null
  # columns 1 (t) and 2 (q) of trace.csv, first 3 s
  awk -F, 'NR==1 {print "t,y"; next} $1+0 <= 3.0000001 {print $1","$2}' "$tmp/$s/trace.csv" > "$out/$s.csv"
done
rm -rf "$tmp"
tools/.venv/bin/python tools/step_info_fixtures.py "$out"
