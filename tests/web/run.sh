#!/usr/bin/env bash
# Runs the page's Playwright tests: tests/web/run.sh POREFLOWD_BINARY [ARTIFACTS_DIR]
# (ctest's Web.Page; deploy/test.sh installs chromium and runs npm ci here first).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
[ -x "${1:-}" ] || { echo "usage: $0 POREFLOWD_BINARY [ARTIFACTS_DIR]" >&2; exit 2; }
if [ ! -d "$here/node_modules/playwright-core" ]; then
  echo "tests/web: playwright-core is missing: run (cd tests/web && npm ci)" >&2
  exit 1
fi
chromium="${CHROMIUM:-/usr/bin/chromium}"
[ -x "$chromium" ] || { echo "tests/web: no Chromium at $chromium (deploy/install-deps.sh installs it)" >&2; exit 1; }
export POREFLOWD="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
export ARTIFACTS="$(mkdir -p "${2:-web-artifacts}" && cd "${2:-web-artifacts}" && pwd)"
export CHROMIUM="$chromium"
cd "$here"
exec node --test --test-reporter=spec page.test.mjs
