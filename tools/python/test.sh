#!/usr/bin/env bash
# The Python package end to end: a virtual environment (target/py-venv, reused), the package
# built from the repository with pip (maturin from PyPI, as a user would), its pytest suite
# against the CLI, and examples/paper.ipynb executed. Usage: tools/python/test.sh [RSMC_BIN]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
bin=${1:-target/debug/rsmc}
[ -x "$bin" ] || cargo build -q -p rsmc-cli
venv=target/py-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check maturin numpy pytest control matplotlib nbclient nbformat ipykernel
cargo fmt --check --manifest-path crates/rsmc-py/Cargo.toml
# the package's own build directory, kept between runs
CARGO_TARGET_DIR="$root/target/py-build" "$venv/bin/pip" install -q --disable-pip-version-check ./crates/rsmc-py
RSMC_BIN="$bin" RSMC_ROOT="$root" "$venv/bin/python" -m pytest -q crates/rsmc-py/tests
"$venv/bin/python" tools/python/run-notebook.py examples/paper.ipynb 2>/dev/null
