#!/usr/bin/env bash
# The batched engine against the strongest Python peers of the same batch (numba prange over
# both cores, JAX vmap + lax.scan on the CPU in float64), each first checked against rsmc's IAE
# of every trajectory. Installs numpy, numba and jax[cpu] into bench/compare/.venv.
# Usage: bench/compare/run-batch.sh [B]   (B trajectories, default 4096)
set -euo pipefail
cd "$(dirname "$0")"
root=$(cd ../.. && pwd)
# Ctrl-C and SIGTERM end the run at once (../lib.sh)
source ../lib.sh
[ -x .venv/bin/python ] || run python3 -m venv .venv
run .venv/bin/pip install -q numpy numba "jax[cpu]"
run env -C "$root" cargo build --release -q -p rsmc-sim --example batch_peers
run .venv/bin/python batch_peers.py "$root/target/release/examples/batch_peers" "${1:-4096}"
