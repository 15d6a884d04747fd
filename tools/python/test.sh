#!/usr/bin/env bash
# The Python package end to end, as two kinds of user get it:
#  1. a developer: `pip install ./crates/rsmc-py` into target/py-venv (reused), built by
#     maturin from PyPI with the Rust toolchain, and imported there;
#  2. a user without Rust: one abi3 wheel (every CPython >= 3.9) built by `maturin build`
#     into target/wheels, installed into a venv made fresh each time (target/py-wheel-venv)
#     with no cargo or rustc on PATH; the pytest suite and examples/paper.ipynb run there.
# The references the tests check against (python-control, Pinocchio, MuJoCo, rtamt; ~1 GB
# installed) go into the second venv only: installing them twice cost ~2 minutes and a
# second download of each on a fresh machine.
# Usage: tools/python/test.sh [RSMC_BIN]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
bin=${1:-target/debug/rsmc}
# (the test suite's build, as `cargo xtask python` makes it: `cargo build -p rsmc-cli` would
# resolve other features and rebuild the simulator)
[ -x "$bin" ] || cargo test -q --workspace --no-run
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
deps=(numpy pytest control matplotlib nbclient nbformat ipykernel pin mujoco rtamt)
pip_q=(-q --disable-pip-version-check)

venv=target/py-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install "${pip_q[@]}" maturin
cargo fmt --check --manifest-path crates/rsmc-py/Cargo.toml

# the wheel: the package's own build directory, kept between runs (pip's build below reuses it)
export CARGO_TARGET_DIR="$root/target/py-build"
rm -rf target/wheels
"$venv/bin/maturin" build --release --quiet -m crates/rsmc-py/Cargo.toml -o target/wheels
wheels=(target/wheels/rsmc-*-cp39-abi3-*.whl)
[ "${#wheels[@]}" -eq 1 ] && [ -f "${wheels[0]}" ] || {
  echo "expected one abi3 wheel in target/wheels, found: $(ls target/wheels)" >&2
  exit 1
}
echo "wheel: ${wheels[0]}"

# the developer's install from the source tree
"$venv/bin/pip" install "${pip_q[@]}" ./crates/rsmc-py
RSMC_BIN="$bin" RSMC_ROOT="$root" "$venv/bin/python" -c "import rsmc; assert rsmc.run('paper-step', trace=False).status == 'completed'"
unset CARGO_TARGET_DIR

# the user without Rust: a fresh venv, PATH without any directory holding cargo or rustc
clean_path=""
IFS=: read -ra dirs <<<"$PATH"
for d in "${dirs[@]}"; do
  [ -e "$d/cargo" ] || [ -e "$d/rustc" ] || clean_path="${clean_path:+$clean_path:}$d"
done
fresh=target/py-wheel-venv
rm -rf "$fresh"
python3 -m venv "$fresh"
env PATH="$root/$fresh/bin:$clean_path" bash -euo pipefail -c '
  if command -v cargo >/dev/null || command -v rustc >/dev/null; then
    echo "cargo or rustc still on PATH" >&2; exit 1
  fi
  pip install "$@"
' _ "${pip_q[@]}" "${wheels[0]}" "${deps[@]}"
env PATH="$root/$fresh/bin:$clean_path" "$fresh/bin/python" -c \
  "import rsmc; assert '/$fresh/' in rsmc.__file__, rsmc.__file__; print('rsmc from', rsmc.__file__)"
env PATH="$root/$fresh/bin:$clean_path" RSMC_BIN="$bin" RSMC_ROOT="$root" \
  "$fresh/bin/python" -m pytest -q -p no:cacheprovider crates/rsmc-py/tests
env PATH="$root/$fresh/bin:$clean_path" RSMC_ROOT="$root" \
  "$fresh/bin/python" tools/python/run-notebook.py examples/paper.ipynb 2>/dev/null
