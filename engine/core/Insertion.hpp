#pragma once
/// @file Insertion.hpp
/// Random insertion of non-overlapping spheres, and settling a packing to rest.
#include <cstdint>
#include <functional>

#include "engine/core/Simulation.hpp"

namespace poreflow::engine {

/// Where and what to insert.
struct InsertionSpec {
  std::size_t count = 0;  ///< spheres to insert
  double radius_m = 0.0;  ///< their radius
  /// The room kept from walls and the frame (0: radius_m): a sphere inserted to grow needs its
  /// full radius there, or it would grow into a strut faster than the strut can push it away.
  double clearance_radius_m = 0.0;
  MaterialIndex material = 0;
  Vec3 region_lo_m = Vec3::Zero();  ///< sphere centres lie in [lo + r, hi - r] on every axis
  Vec3 region_hi_m = Vec3::Zero();
  /// Minimum gap between surfaces, as a fraction of the radius (a loose insertion).
  double gap_fraction = 0.0;
  /// Attempts per sphere before giving up.
  std::size_t attempts_per_sphere = 1000;
  /// Place as many as fit (up to count) instead of failing when a sphere finds no room.
  bool allow_fewer = false;
};

/// Random sequential addition with the simulation's Rng: each sphere is placed uniformly in the
/// region where it overlaps neither the spheres already there (minimum image across periodic
/// axes), nor the walls, nor the frame (struts, nodes, plates) when the simulation has one.
/// Throws InputError when the region is too small for the spheres or when fewer than `count`
/// could be placed.
/// @return the id of the first inserted sphere (ids are consecutive)
ParticleId insertRandom(Simulation& sim, const InsertionSpec& spec);

/// Fills a region that falling spheres cannot reach from above in reasonable time (the pores of
/// a frame): rounds of random insertion (allow_fewer), each followed by `settle_steps` steps in
/// which the new spheres drop to the bottom of their pore and make room above them, until
/// `spec.count` are in or a round adds fewer than `min_gain` of them, or after `max_rounds`.
/// @return the spheres inserted; `particle_steps`, if given, is increased by the rounds' steps
/// times the spheres present
/// `stop`, if given, is asked every 1000 steps; when it says true the fill ends there (the
/// spheres placed so far stay). `round_done`, if given, hears after each round's insertion the
/// round (from 1) and the spheres placed so far.
std::size_t fillByRounds(Simulation& sim, const InsertionSpec& spec, std::uint64_t settle_steps, double min_gain = 0.01,
                         int max_rounds = 40, double* particle_steps = nullptr, const std::function<bool()>& stop = {},
                         const std::function<void(int, std::size_t)>& round_done = {});

/// The paper's fill of a box with a frame: spheres into the frame's pores by rounds
/// (fillByRounds), up to the count a settled packing of `frame_phi` would hold there, then the
/// rest at random above the frame at packing fraction `loose_phi` (random insertion stays easy
/// below ~0.3). Spheres poured from above alone would reach the frame's lower pores only by
/// intermittent flow through pores of a few diameters, which takes seconds of simulated time.
struct FrameFillSpec {
  std::size_t count = 0;
  double radius_m = 0.0;
  MaterialIndex material = 0;
  double frame_top_m = 0.0;           ///< the frame fills z in [box bottom, frame_top]
  double frame_pore_volume_m3 = 0.0;  ///< its volume less the struts'
  double frame_phi = 0.58;
  double loose_phi = 0.25;
  std::uint64_t round_settle_steps = 0;  ///< steps for a sphere to drop through a pore
  /// Asked every 1000 steps of the rounds (a 20 mm frame takes minutes to fill): true ends the
  /// fill unfinished, with FrameFillResult::stopped set.
  std::function<bool()> stop;
  /// Hears after each round in the frame the round (from 1) and the spheres placed in it so far.
  std::function<void(int, std::size_t)> round_done;
};
struct FrameFillResult {
  std::size_t in_frame = 0;     ///< spheres inserted into the frame
  double top_m = 0.0;           ///< top of the region the rest was inserted in
  double particle_steps = 0.0;  ///< of the rounds' settling
  bool stopped = false;         ///< FrameFillSpec::stop ended it: the box is not filled
};
FrameFillResult fillFrameThenAbove(Simulation& sim, const FrameFillSpec& spec);
/// The spheres fillFrameThenAbove puts into the frame at most, and the top of the region above
/// it for the rest if they all go in (for sizing the box before the fill), over a box of
/// cross-section `area_m2`.
std::size_t frameFillCount(const FrameFillSpec& spec);
double frameFillTop(const FrameFillSpec& spec, std::size_t in_frame, double area_m2);

/// The fill by growth in place: every sphere inserted at once, at the radius at which random
/// sequential addition fills the bed's region to `insert_phi` (easy below ~0.3), into the
/// frame's pores, which at full size hold them at `pore_phi`, and the region above them, which
/// at full size holds the rest at `grow_phi`; then
/// grown to full size in `increments` equal factors over `grow_steps` steps under gravity. The
/// bed starts where it will settle, so that no sphere falls further than the gap between
/// grow_phi and the settled packing fraction (a pour from a loose region above the frame falls
/// tens of millimetres, and the pores take rounds of their own).
struct GrowthFillSpec {
  std::size_t count = 0;
  double radius_m = 0.0;  ///< the full radius
  MaterialIndex material = 0;
  double bottom_m = 0.0;              ///< the bed's region starts here (the outlet plane)
  double frame_top_m = 0.0;           ///< the frame spans [bottom, frame_top]
  double frame_pore_volume_m3 = 0.0;  ///< the frame's volume less the struts'
  double grow_phi = 0.5;
  double pore_phi = 0.45;
  double insert_phi = 0.3;
  std::uint64_t grow_steps = 5000;
  int increments = 100;
  /// Increments already done (a fill resumed from a checkpoint taken after one): the spheres
  /// are in and grown that far, so the fill goes on with the next.
  int increments_done = 0;
  /// Asked after each increment but the last: true ends the fill unfinished
  /// (GrowthFillResult::stopped), to be resumed with increments_done.
  std::function<bool()> stop;
  /// Hears after each increment's steps how many increments are done: a state to checkpoint.
  std::function<void(int)> increment_done;
};
struct GrowthFillResult {
  double top_m = 0.0;       ///< top of the region the spheres were inserted in
  std::uint64_t steps = 0;  ///< of the growth, in this call
  bool stopped = false;
};
GrowthFillResult fillByGrowth(Simulation& sim, const GrowthFillSpec& spec);
/// The top of the region fillByGrowth inserts into, over a box of cross-section `area_m2`.
double growthFillTop(const GrowthFillSpec& spec, double area_m2);
/// The spheres fillByGrowth inserts into the frame's pores.
std::size_t growthFillInFrame(const GrowthFillSpec& spec);

/// Settling criterion and its limits.
struct SettleSpec {
  /// Settled when the mean kinetic energy per particle falls below this fraction of m g d (the
  /// energy of lifting a mean particle by its own diameter): 1e-6 is a speed of ~ 1e-3 sqrt(g d).
  double ke_ratio = 1e-6;
  std::uint64_t min_steps = 1000;  ///< never settled before this (the bed must form first)
  std::uint64_t max_steps = 2000000;
  std::uint64_t check_every = 100;
  std::uint64_t steps_done = 0;  ///< steps already taken (a settling resumed from a checkpoint)
};

struct SettleResult {
  bool settled;
  std::uint64_t steps;  ///< steps_done included
  double ke_per_particle_J;
  double ke_ratio;       ///< ke_per_particle_J over the mean m g d, the quantity compared with spec
  bool stopped = false;  ///< the check said stop
};

/// Steps until the criterion holds or max_steps pass (counting steps_done); `check`, if given,
/// sees the state at every check and returns false to stop there (a cancel, a checkpoint due is
/// its business). The one settling loop of the engine: benches and the experiment use it.
SettleResult settle(Simulation& sim, const SettleSpec& spec,
                    const std::function<bool(const SettleResult&)>& check = {});

}  // namespace poreflow::engine
