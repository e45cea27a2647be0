#pragma once
/// @file Insertion.hpp
/// Random insertion of non-overlapping spheres, and settling a packing to rest.
#include <cstdint>
#include <functional>

#include "engine/Simulation.hpp"

namespace poreflow::engine {

/// Where and what to insert.
struct InsertionSpec {
  std::size_t count = 0;          ///< spheres to insert
  double radius_m = 0.0;          ///< their radius
  MaterialIndex material = 0;
  Vec3 region_lo_m = Vec3::Zero();  ///< sphere centres lie in [lo + r, hi - r] on every axis
  Vec3 region_hi_m = Vec3::Zero();
  /// Minimum gap between surfaces, as a fraction of the radius (a loose insertion).
  double gap_fraction = 0.0;
  /// Attempts per sphere before giving up.
  std::size_t attempts_per_sphere = 1000;
};

/// Random sequential addition with the simulation's Rng: each sphere is placed uniformly in the
/// region where it overlaps neither the spheres already there (minimum image across periodic
/// axes), nor the walls, nor the frame (struts, nodes, plates) when the simulation has one.
/// Throws InputError when the region is too small for the spheres or when fewer than `count`
/// could be placed.
/// @return the id of the first inserted sphere (ids are consecutive)
ParticleId insertRandom(Simulation& sim, const InsertionSpec& spec);

/// Settling criterion and its limits.
struct SettleSpec {
  /// Settled when the mean kinetic energy per particle falls below this fraction of m g d (the
  /// energy of lifting a mean particle by its own diameter): 1e-6 is a speed of ~ 1e-3 sqrt(g d).
  double ke_ratio = 1e-6;
  std::uint64_t min_steps = 1000;   ///< never settled before this (the bed must form first)
  std::uint64_t max_steps = 2000000;
  std::uint64_t check_every = 100;
};

struct SettleResult {
  bool settled;
  std::uint64_t steps;
  double ke_per_particle_J;
  double ke_ratio;  ///< ke_per_particle_J over the mean m g d, the quantity compared with spec
};

/// Steps until the criterion holds or max_steps pass; `progress`, if given, sees the state at
/// every check.
SettleResult settle(Simulation& sim, const SettleSpec& spec,
                    const std::function<void(const SettleResult&)>& progress = {});

}  // namespace poreflow::engine
