#pragma once
/// @file SimdPath.hpp
/// The instruction set the engine's vectorised loops run (the pair kernel, PairBatch.hpp; the
/// integrator's sweeps, Integrator.hpp): each is compiled for any x86-64 (SSE2), AVX2 and
/// AVX-512, and the process takes the widest its CPU has. Every path gives the same bits
/// (docs/engine.md, "The pair kernel and the vectorised sweeps").
#include <optional>
#include <string_view>

namespace poreflow::engine {

enum class SimdPath { Baseline, Avx2, Avx512 };

/// Whether this machine runs `path`.
bool simdPathAvailable(SimdPath path);

/// The path the loops take: the widest the machine has, unless chosen otherwise.
SimdPath simdPath();

/// Chooses the path (tests and benchmarks compare them); throws std::invalid_argument where the
/// machine lacks it. Not for use while a simulation steps.
void setSimdPath(SimdPath path);

/// "baseline", "avx2" or "avx512".
const char* simdPathName(SimdPath path);

/// The path of that name, if there is one.
std::optional<SimdPath> simdPathNamed(std::string_view name);

}  // namespace poreflow::engine
