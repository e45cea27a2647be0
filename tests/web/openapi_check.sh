#!/usr/bin/env bash
# Checks schema/openapi.yaml against the daemon: tests/web/openapi_check.sh BUILD_DIR
# (ctest's Api.OpenApiMatchesRoutes). The spec must be valid OpenAPI, and its routes must be
# exactly those `BUILD_DIR/orchestrator/poreflowd --routes` prints (openapi.check.mjs; its
# validator and YAML parser are pinned by package-lock.json: run npm ci here first).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
[ -n "${1:-}" ] || { echo "usage: $0 BUILD_DIR" >&2; exit 2; }
daemon="$1/orchestrator/poreflowd"
[ -x "$daemon" ] || { echo "tests/web: no poreflowd at $daemon" >&2; exit 1; }
for module in @seriousme/openapi-schema-validator yaml; do
  if [ ! -d "$here/node_modules/$module" ]; then
    echo "tests/web: $module is missing: run (cd tests/web && npm ci)" >&2
    exit 1
  fi
done
routes="$(mktemp "${TMPDIR:-/tmp}/poreflowd-routes.XXXXXX")"
trap 'rm -f "$routes"' EXIT
"$daemon" --routes > "$routes" || { echo "tests/web: $daemon --routes failed (exit $?)" >&2; exit 1; }
cd "$here"
node openapi.check.mjs "$(cd "$here/../.." && pwd)/schema/openapi.yaml" "$routes"
