#!/usr/bin/env bash
# Builds the static site into web/dist/: rsmc-sim as WebAssembly (crates/rsmc-wasm, profile
# "wasm"), the page, and uPlot from npm (pinned in package-lock.json). Plain files: publish
# web/dist/ as it is, or serve it from the binary with `rsmc serve` (rebuild rsmc-cli after
# this script so that it embeds them).
set -euo pipefail
cd "$(dirname "$0")"
rustup target add wasm32-unknown-unknown >/dev/null 2>&1 || true
[ -d node_modules/uplot ] || npm ci --no-audit --no-fund >/dev/null
(cd .. && cargo build -q -p rsmc-wasm --profile wasm --target wasm32-unknown-unknown)
rm -rf dist.tmp && mkdir dist.tmp
cp src/index.html src/app.js src/style.css dist.tmp/
cp node_modules/uplot/dist/uPlot.iife.min.js node_modules/uplot/dist/uPlot.min.css dist.tmp/
cp ../target/wasm32-unknown-unknown/wasm/rsmc_wasm.wasm dist.tmp/
rm -rf dist && mv dist.tmp dist
size=$(stat -c %s dist/rsmc_wasm.wasm)
echo "web/dist: $(ls dist | wc -l) files; rsmc_wasm.wasm ${size} bytes"
