#pragma once
/// @file Simulation.hpp
/// A DEM simulation: particles, walls, neighbour list, contact history (ContactState.hpp) and
/// the schedule of the velocity-Verlet step. Built from a validated SimulationConfig; the
/// thread pool is injected.
#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/Constants.hpp"
#include "engine/core/ContactState.hpp"
#include "engine/core/Domain.hpp"
#include "engine/core/Material.hpp"
#include "engine/core/NeighbourList.hpp"
#include "engine/core/ParticleStore.hpp"
#include "engine/core/Rng.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/core/contact/ContactLaw.hpp"
#include "engine/core/frame/Frame.hpp"
#include "engine/core/frame/FrameGrid.hpp"

namespace poreflow::engine {

/// Most plane walls a simulation holds (box walls included): wall contacts are a 32-bit mask.
inline constexpr std::size_t kMaxWalls = 32;

/// Everything that defines a simulation except its particles.
struct SimulationConfig {
  std::vector<Material> materials;  ///< at least one
  Box box;
  std::vector<Wall> walls;  ///< plane walls beyond those of Boundary::Walls axes
  Vec3 gravity_m_per_s2{0.0, 0.0, -kG_m_per_s2};
  double dt_s = 0.0;  ///< time step [s], > 0 and <= the Rayleigh time
  contact::ModelSwitches model;
  /// Verlet skin [m]; 0 means 0.1 of the largest diameter present at the first step.
  double skin_m = 0.0;
  /// A contact overlap beyond this fraction of the smaller radius stops the run (BlowUpError).
  double max_overlap_fraction = 0.25;
  std::uint64_t seed = 1;  ///< seeds the simulation's Rng (insertion, ...)

  /// Throws InputError naming the first invalid field.
  void validate() const;
};

/// Wall-clock seconds spent in each phase of the step, for the benchmark's split.
struct PhaseTimes {
  double neighbour_s = 0.0;  ///< re-sorting and list builds (the displacement check is in drift)
  double force_s = 0.0;      ///< pair and wall contacts, rolling torques, the closing half kick
  double integrate_s = 0.0;  ///< opening half kick, drift and the displacement check
};

/// Summary of the contacts of one particle, for trajectory output.
struct ContactSummary {
  int contacts = 0;
  double max_overlap_m = 0.0;
};

class Simulation {
 public:
  Simulation(SimulationConfig config, ThreadPool& pool);

  /// Adds a sphere; validates radius (> 0, finite), material index, finite state.
  /// @return the particle's stable id
  ParticleId addParticle(const Vec3& position_m, const Vec3& velocity_m_per_s, const Vec3& omega_rad_per_s,
                         double radius_m, MaterialIndex material);

  /// Scales every sphere's radius by `factor` (> 0), with the mass and moment of inertia of its
  /// material's density: the growth of a fill in place. Contacts and their histories stay; the
  /// list is rebuilt at the next step, as the cutoffs change. Throws InputError for a factor
  /// that is not a positive number or a radius whose Rayleigh time falls below dt.
  void scaleRadii(double factor);

  /// Removes the particles for which remove[i] is true (by current index). Contact history of
  /// the remaining pairs is kept.
  void removeParticles(const std::vector<char>& remove);

  /// One velocity-Verlet step of dt. Throws BlowUpError on NaN or excessive overlap.
  void step();
  void run(std::uint64_t steps) {
    for (std::uint64_t s = 0; s < steps; ++s) step();
  }

  const SimulationConfig& config() const { return m_config; }
  /// The particles. Along a periodic axis a position is brought back into the box at each
  /// neighbour-list build, so between builds it may lie up to half a skin outside.
  const ParticleStore& particles() const { return m_particles; }
  /// All walls: those of the box's walled axes first, then config().walls.
  const std::vector<Wall>& walls() const { return m_walls; }
  /// The index in walls() of config().walls[k].
  std::size_t configWall(std::size_t k) const { return m_walls.size() - m_config.walls.size() + k; }
  /// Puts a porous frame (struts and nodes, engine/core/frame/Frame.hpp) into the box, of the given
  /// material. Spheres touch it with the same law as everything else (ForceLoop.cpp); it is
  /// fixed, of infinite mass. Throws InputError for a bad material index.
  void setFrame(std::shared_ptr<const frame::Frame> frame, MaterialIndex material);
  const frame::Frame* frame() const { return m_frame.get(); }
  const std::shared_ptr<const frame::Frame>& sharedFrame() const { return m_frame; }
  /// The frame's grid if one is built that lists every part within `reach` of each cell (the
  /// neighbour build makes one for the largest radius plus a skin), else null.
  const frame::FrameGrid* frameGridCovering(double reach) const {
    return m_frame_grid && reach <= m_frame_grid_margin_m ? m_frame_grid.get() : nullptr;
  }
  /// Contacts of particle i with the frame at the last force evaluation.
  int frameContactCount(ParticleIndex i) const;

  /// Sets a wall's prescribed velocity (e.g. releasing the plate).
  void setWallVelocity(std::size_t wall, const Vec3& velocity_m_per_s);
  /// Changes the contact law's switches from the next force evaluation on (a job's, at the
  /// release; the forces of this step stay those of the old law).
  void setModelSwitches(const contact::ModelSwitches& model) { m_config.model = model; }

  double time() const { return m_time_s; }
  std::uint64_t stepCount() const { return m_step; }
  double dt() const { return m_config.dt_s; }
  Rng& rng() { return m_rng; }
  const Rng& rng() const { return m_rng; }
  const NeighbourList& neighbourList() const { return m_list; }
  std::uint64_t rebuildCount() const { return m_rebuilds; }
  /// The listed pairs whose second particle lies in a later thread's chunk: evaluated apart, in a
  /// phase of their own (ForceLoop.cpp). Their share grows with the thread count.
  std::size_t crossingPairCount() const { return m_cross_pair.size(); }
  const PhaseTimes& phaseTimes() const { return m_times; }
  ParticleId nextId() const { return m_next_id; }

  /// Current index of a particle, or nullopt if it is gone. O(N).
  std::optional<ParticleIndex> indexOf(ParticleId pid) const;

  /// Translational plus rotational kinetic energy [J], summed in index order.
  double kineticEnergy() const;

  /// Contacts of one particle at the current positions (pairs of the list and walls).
  ContactSummary contactSummary(ParticleIndex i) const;

  /// Makes sure the neighbour list and the forces of the current state exist (done by the first
  /// step(); call it to read forces before stepping).
  void prepare();

  /// The contact history carried between steps (pairs, walls, frame).
  const ContactState& contacts() const { return m_contacts; }
  /// The pairs' non-zero histories keyed by particle ids, sorted by key.
  std::vector<HistoryEntry> pairHistory() const { return m_contacts.keyedPairs(m_list, m_particles.id); }

  /// Velocities and spins may be edited here before stepping (a thrown or stirred state); the
  /// number of particles may not (use addParticle).
  ParticleStore& mutableParticles() { return m_particles; }

 private:
  // --- checkpoint support: only Checkpoint.cpp reads and replaces the whole dynamic state -------
  friend struct CheckpointCodec;
  /// What a checkpoint holds beyond the configuration and the particles.
  struct DynamicState {
    std::array<std::uint64_t, 4> rng{};
    double time_s = 0.0;
    std::uint64_t step = 0;
    std::uint64_t rebuilds = 0;
    ParticleId next_id = 0;
    double skin_m = 0.0;
    bool forces_valid = false;
    std::vector<Vec3> wall_points;  ///< current wall positions
    std::vector<Vec3> wall_velocities;
    std::vector<double> ref_x, ref_y, ref_z;    ///< neighbour-list reference positions, if valid
    ContactState contacts;                      ///< pairs detached (keyed)
    std::shared_ptr<const frame::Frame> frame;  ///< null without a frame
    MaterialIndex frame_material = 0;
  };
  DynamicState dynamicState() const;
  /// Replaces the dynamic state (the particles must already be in the store, in saved order).
  void restoreDynamicState(DynamicState s);

  /// The list no longer fits the particles: the pairs' histories are kept by particle ids.
  void invalidateList();
  void rebuild();
  /// (Re)builds the frame's grid when there is a frame and particles outgrew its margin.
  void ensureFrameGrid(double r_max);
  /// Each particle's frame parts within its radius plus half a skin, from the positions of the
  /// neighbour list's build (the frame is fixed, so these hold until the next build).
  void buildFrameNear(const double* x, const double* y, const double* z);
  /// All contact forces and torques of the current state (ForceLoop.cpp). With close_step, each
  /// particle's closing half kick (and its NaN check) follows as soon as its force is complete,
  /// which saves a pass over the particles.
  void computeForces(bool update_history, bool close_step);
  /// One evaluation's phases and laws, compiled once for the paper's law (switches folded) and
  /// once for any law (ForceLoop.cpp).
  template <bool kPaper>
  class ForcePass;
  void resizeContactArrays();
  /// The crossing pairs of the current list and thread count (ForceLoop.cpp).
  void indexChunkCrossings();
  /// The walls each particle may touch before the next rebuild (ForceLoop.cpp).
  void findWallCandidates();
  /// Opening half kick and drift; returns the largest squared displacement since the last build.
  double drift();
  [[noreturn]] void reportNonFinite(std::size_t i) const;

  SimulationConfig m_config;
  ThreadPool& m_pool;
  PairTable m_pair_table;
  std::vector<Wall> m_walls;
  ParticleStore m_particles;
  NeighbourList m_list;
  ContactState m_contacts;
  // Per-pair results of the last force evaluation, parallel to the list's pairs.
  /// Touched at the last evaluation. Not a char type: stores through char may alias anything, and
  /// the compiler would then reload every array pointer in the pair loop after each store.
  enum class Touched : std::uint8_t { No, Yes };
  std::vector<Touched> m_pair_contact;
  std::vector<double> m_pair_rolling_capacity;  ///< mu_r |F_N| R of pair k [N m], 0 if apart
  /// A particle's sums during the force loop; one cache line, as the j side is scattered.
  struct alignas(64) Accumulator {
    Vec3 force = Vec3::Zero();
    Vec3 torque = Vec3::Zero();
    double capacity = 0.0;  ///< summed rolling capacity of its contacts [N m]
  };
  std::vector<Accumulator> m_acc;
  /// What the rolling sweep reads of a particle with a rolling contact.
  struct RollingState {
    Vec3 predicted_omega = Vec3::Zero();  ///< omega + dt T/I before rolling torques [rad/s]
    double inv_inertia = 0.0;             ///< 1/I [1/(kg m^2)]
  };
  std::vector<RollingState> m_rolling_state;
  std::vector<double> m_inv_rolling_capacity;    ///< 1 / summed capacity, 0 without a rolling contact
  std::vector<Vec3> m_rolling_acc;               ///< rolling torque sums [N m]
  std::vector<double> m_wall_rolling_capacity;   ///< mu_r |F_N| r per (particle, wall), if touching
  std::vector<std::uint32_t> m_wall_contacts;    ///< bit w set: particle touches wall w
  std::vector<std::uint32_t> m_wall_candidates;  ///< bit w set: within the skin of wall w at the build
  std::vector<Vec3> m_wall_ref_points;           ///< wall points at the build
  // Crossing pairs (ForceLoop.cpp): row i in one thread's chunk, j in a later one.
  struct CrossResult {
    Vec3 force_i, torque_i, torque_j;
    double capacity;
    bool contact;
  };
  std::vector<PairIndex> m_cross_pair;        ///< pair index, ascending
  std::vector<std::size_t> m_cross_start;     ///< per chunk of i: its range of crossings
  std::vector<std::uint32_t> m_incoming;      ///< crossings by (j, row), grouped by chunk of j
  std::vector<std::size_t> m_incoming_start;  ///< per chunk of j: its range of m_incoming
  std::vector<CrossResult> m_cross_result;
  std::vector<Vec3> m_cross_rolling;      ///< rolling torque on i of each crossing
  std::vector<ParticleIndex> m_pair_row;  ///< row particle i of pair k
  /// Per thread: the touching pairs of its chunk found by phase 1, in pair order, which the
  /// rolling sweep reuses (ForceLoop.cpp).
  std::vector<std::vector<PairIndex>> m_touching;
  std::vector<std::size_t> m_touching_count;
  /// Phase 1 lists the touching pairs of about this many listed pairs at a time.
  static constexpr PairIndex kBlockPairs = 256;
  bool m_any_rolling_friction = false;
  // The porous frame: parts found through a static grid; per particle, its frame contacts.
  std::shared_ptr<const frame::Frame> m_frame;
  MaterialIndex m_frame_material = 0;
  std::unique_ptr<frame::FrameGrid> m_frame_grid;
  double m_frame_grid_margin_m = 0.0;                           ///< the largest particle radius it was built for
  std::vector<std::uint32_t> m_frame_near_start, m_frame_near;  ///< per particle (CSR): parts near it
  std::vector<std::size_t> m_nonfinite;                         ///< per thread: first non-finite particle
  Rng m_rng;
  double m_time_s = 0.0;
  std::uint64_t m_step = 0;
  std::uint64_t m_rebuilds = 0;
  ParticleId m_next_id = 0;
  bool m_list_valid = false;
  bool m_forces_valid = false;
  PhaseTimes m_times;
};

}  // namespace poreflow::engine
