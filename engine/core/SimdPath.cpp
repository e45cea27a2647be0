/// @file SimdPath.cpp
#include "engine/core/SimdPath.hpp"

#include <stdexcept>
#include <string>

namespace poreflow::engine {

namespace {

SimdPath widestPath() {
  return __builtin_cpu_supports("avx512f") ? SimdPath::Avx512
         : __builtin_cpu_supports("avx2")  ? SimdPath::Avx2
                                           : SimdPath::Baseline;
}

SimdPath g_path = widestPath();

}  // namespace

bool simdPathAvailable(SimdPath path) {
  switch (path) {
    case SimdPath::Avx2:
      return __builtin_cpu_supports("avx2");
    case SimdPath::Avx512:
      return __builtin_cpu_supports("avx512f");
    default:
      return true;
  }
}

SimdPath simdPath() { return g_path; }

void setSimdPath(SimdPath path) {
  if (!simdPathAvailable(path))
    throw std::invalid_argument(std::string("this machine has no ") + simdPathName(path) + " instructions");
  g_path = path;
}

const char* simdPathName(SimdPath path) {
  return path == SimdPath::Avx512 ? "avx512" : path == SimdPath::Avx2 ? "avx2" : "baseline";
}

std::optional<SimdPath> simdPathNamed(std::string_view name) {
  for (const SimdPath path : {SimdPath::Baseline, SimdPath::Avx2, SimdPath::Avx512})
    if (name == simdPathName(path)) return path;
  return std::nullopt;
}

}  // namespace poreflow::engine
