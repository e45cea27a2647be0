#pragma once
/// @file Fnv1a.hpp
/// FNV-1a 64-bit hash: the checksum of checkpoints and the job spec's hash.
#include <cstdint>
#include <string_view>

namespace poreflow::engine {

inline std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

}  // namespace poreflow::engine
