#!/usr/bin/env bash
# The page end to end: Debian's chromium (installed when missing, as root), the front-end
# packages from package-lock.json, the site built (web/build.sh), the CLI rebuilt so that
# `rsmc serve` embeds it, and the browser test against it. Usage: web/test.sh [profile]
set -euo pipefail
cd "$(dirname "$0")"
profile=${1:-dev}
if [ ! -x /usr/bin/chromium ]; then
  echo "installing chromium (Debian)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
npm ci --no-audit --no-fund >/dev/null
bash build.sh
if [ "$profile" = dev ]; then
  # the test suite's build: `cargo build -p rsmc-cli` would resolve features without the
  # dev-dependencies and rebuild the simulator (10+ minutes on 2 cores) for the same code
  (cd .. && cargo test -q --workspace --no-run)
else
  (cd .. && cargo build -q --profile "$profile" -p rsmc-cli)
fi
dir=debug; [ "$profile" = dev ] || dir=$profile
node test/page.test.mjs "../target/$dir/rsmc"
