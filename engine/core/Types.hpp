#pragma once
/// @file Types.hpp
/// Basic types shared by the whole engine. All quantities are SI (m, kg, s, N, Pa, rad).
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <cstdint>

namespace poreflow::engine {

/// 3-vector of doubles used at function boundaries (positions [m], velocities [m/s], ...).
using Vec3 = Eigen::Vector3d;

/// Index of a particle in the ParticleStore arrays. 32 bits: a study never holds 4e9 spheres,
/// and the halved neighbour-list footprint matters more than the range. Indices change when
/// the store is spatially re-sorted; use ParticleId to follow a particle.
using ParticleIndex = std::uint32_t;

/// Stable identity of a particle, fixed at insertion, kept across re-sorting and checkpoints.
using ParticleId = std::uint32_t;

/// Index of a pair in the neighbour list's CSR arrays (can exceed 2^32 only far beyond our sizes,
/// but offsets are 64-bit so that row_start arithmetic never overflows).
using PairIndex = std::uint64_t;

/// Index into the material table.
using MaterialIndex = std::uint16_t;

}  // namespace poreflow::engine
