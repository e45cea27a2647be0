#!/usr/bin/env bash
# check_layers.sh ROOT: fails (exit 1, naming file, line and rule) when a source file under
# ROOT/engine includes what its layer may not. The layers are engine/CMakeLists.txt's:
#   core        engine/core only; no JSON, no CGAL
#   io          core, io              stats   core, stats
#   frame       core, frame (CGAL)    bench   core, frame, bench
#   experiment  core, io, stats, frame, experiment
# and nothing in engine/ includes orchestrator/.
set -u
root=${1:?usage: check_layers.sh ROOT}
declare -A allowed=(
  [core]="core"
  [io]="core io"
  [stats]="core stats"
  [frame]="core frame"
  [bench]="core frame bench"
  [experiment]="core io stats frame experiment"
)
status=0
fail() { echo "layer violation: $1"; status=1; }

while IFS= read -r -d '' file; do
  rel=${file#"$root"/}
  layer=$(cut -d/ -f2 <<<"$rel")
  [[ -n ${allowed[$layer]+x} ]] || { fail "$rel is in engine/$layer, which is no known layer"; continue; }
  while IFS=: read -r line text; do
    if [[ $text =~ \#include[[:space:]]*\"orchestrator/ ]]; then
      fail "$rel:$line includes orchestrator/ (the engine must stay usable alone)"
    elif [[ $text =~ \#include[[:space:]]*\"engine/([a-z]+)/ ]]; then
      target=${BASH_REMATCH[1]}
      [[ " ${allowed[$layer]} " == *" $target "* ]] ||
        fail "$rel:$line: engine/$layer may not include engine/$target"
    elif [[ $layer == core && $text =~ \#include[[:space:]]*\<(CGAL|nlohmann)/ ]]; then
      fail "$rel:$line: the DEM core may not include ${BASH_REMATCH[1]}"
    elif [[ $layer != frame && $text =~ \#include[[:space:]]*\<CGAL/ ]]; then
      fail "$rel:$line: only engine/frame may include CGAL"
    fi
  done < <(grep -n '#include' "$file")
done < <(find "$root/engine" -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.cpp.in' \) -print0)
exit $status
