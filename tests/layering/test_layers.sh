#!/usr/bin/env bash
# The layering check passes on the source tree and fails, naming the rule, on each kind of
# violation planted in a scratch tree (so the check itself can fail).
set -u
here=$(cd "$(dirname "$0")" && pwd)
source_dir=${1:?usage: test_layers.sh SOURCE_DIR}
check="$here/check_layers.sh"
failures=0

"$check" "$source_dir" || { echo "FAIL: the source tree breaks its layers"; failures=1; }

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
expect_violation() {  # FILE LINE EXPECTED-MESSAGE-PART
  rm -rf "$scratch/engine"
  mkdir -p "$scratch/engine/core" "$scratch/engine/$(dirname "$1")"
  echo '#include "engine/core/Types.hpp"' > "$scratch/engine/core/Types.hpp"
  printf '%s\n' "$2" > "$scratch/engine/$1"
  local out
  if out=$("$check" "$scratch"); then
    echo "FAIL: engine/$1 with '$2' passed the check"; failures=1
  elif [[ $out != *"$3"* ]]; then
    echo "FAIL: engine/$1 with '$2' reported '$out', not '$3'"; failures=1
  fi
}
expect_violation core/Simulation.cpp '#include "engine/experiment/JobSpec.hpp"' "engine/core may not include engine/experiment"
expect_violation core/Simulation.cpp '#include <CGAL/Delaunay_triangulation_3.h>' "the DEM core may not include CGAL"
expect_violation core/Scene.cpp '#include <nlohmann/json.hpp>' "the DEM core may not include nlohmann"
expect_violation io/Scene.cpp '#include "orchestrator/jobdir/JobDirectory.hpp"' "includes orchestrator/"
expect_violation stats/ClogStatistics.cpp '#include "engine/io/Scene.hpp"' "engine/stats may not include engine/io"
expect_violation experiment/Job.cpp '#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>' "only engine/frame may include CGAL"
expect_violation Loose.cpp '#include <vector>' "no known layer"

[[ $failures == 0 ]] && echo "layering check: the tree passes and all planted violations are caught"
exit $failures
