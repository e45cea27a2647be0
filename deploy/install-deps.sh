#!/usr/bin/env bash
# Installs the Debian packages poreflow builds and tests with; skips what is already there.
# Usage: deploy/install-deps.sh [--with-liggghts]
set -euo pipefail

packages=(cmake g++ make pkg-config libeigen3-dev nlohmann-json3-dev libsqlite3-dev
          libcgal-dev libcpp-httplib-dev libgtest-dev googletest libbenchmark-dev curl
          json-schema-test-suite chromium nodejs clang-format-14 wrk)
# clang-format-14 checks the tree's format (tests/format); wrk runs tests/bench/api_bench.sh.
# chromium and nodejs run the page's tests (tests/web, with playwright-core from npm). nodejs is
# the machine's own where it has one (npm comes with it; playwright-core needs Node.js 20).

for arg in "$@"; do
  case "$arg" in
    --with-liggghts) packages+=(liggghts) ;;
    *) echo "install-deps: unknown option '$arg'" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
