#!/usr/bin/env bash
# Side-by-side comparison of rsmc with pure Python, scipy and Octave on the paper's step case.
# Installs numpy/scipy into bench/compare/.venv and, where Debian's octave installs (as root),
# Octave. Takes a few minutes (the pure-Python and Octave loops dominate).
set -euo pipefail
cd "$(dirname "$0")"
root=$(cd ../.. && pwd)
# Ctrl-C and SIGTERM end the run at once, its scratch removed (../lib.sh)
source ../lib.sh

[ -x .venv/bin/python ] || run python3 -m venv .venv
run .venv/bin/pip install -q numpy scipy
if ! command -v octave >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  echo "installing octave (Debian) ..."
  DEBIAN_FRONTEND=noninteractive run apt-get install -y -qq --no-install-recommends octave >/dev/null 2>&1 \
    || echo "octave did not install; the comparison runs without it"
fi

run env -C "$root" cargo build --release -q -p rsmc-sim --example time_scenario
scen=$(mktemp -d)
scratch "$scen"
cp "$root/scenarios/paper-step.toml" "$scen/rk4.toml"
sed -e 's/^rtol = .*/rtol = 1e-8/' -e 's/^atol = .*/atol = 1e-10/' \
  "$root/scenarios/paper-step-adaptive.toml" > "$scen/adaptive.toml"
run .venv/bin/python compare.py "$root/target/release/examples/time_scenario" "$scen"
