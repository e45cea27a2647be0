#pragma once
/// @file JobSetup.hpp
/// What a job is built from: its frame (or orifice plate), the spheres' size and number, the
/// fill, the box and the simulation's configuration. And the bounds checked before any of it is
/// built, so that a spec too large for one job is refused at once.
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/core/Insertion.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/frame/Frame.hpp"
#include "engine/experiment/JobSpec.hpp"

namespace poreflow::engine::experiment {

/// The most spheres one job may hold.
inline constexpr std::size_t kMaxParticles = 5000000;
/// The settled bed's packing fraction, to size the fill (the paper's bed: 0.575).
inline constexpr double kBedPhi = 0.58;
/// The paper's bed packing fraction, implied by the slope of its Eq. 1, to compare with.
inline constexpr double kPaperBedPhi = 0.575;
/// Random insertion stays easy up to phi ~ 0.3 (RSA jams at 0.38): the fill region above the
/// frame and the re-insertion layer are sized for 0.25.
inline constexpr double kFillPhi = 0.25;
/// The growth fill (GrowthFillSpec, "fill": "growth") grows the spheres above the frame in a
/// region that holds them at this packing fraction at full size: a little looser than the bed,
/// so that the settling drop is a few dp (at 0.56 the settling took 68,000 steps of the default
/// job, at 0.57 45,000).
inline constexpr double kGrowPhi = 0.57;
/// ... and the frame's pores at this: less than a bulk's, as the struts and walls break up a
/// packing there, the more so the smaller D/dp. Filled at 0.56 the growth jammed, squeezed
/// spheres out and launched the bed above; 0.45 settles at D/dp 3.5 but not at 2, where 0.35
/// does (docs/benchmarks.md, "The default job's fill"): 0.58 (1 - 0.78 dp / D) through both.
inline double growthPorePhi(double D_over_dp) { return 0.58 * (1.0 - 0.78 / D_over_dp); }
/// The spheres are inserted where they grow at the radius that fills the region to this: 0.25
/// left a small frame's pores with no room for the last few (struts and walls crowd them).
inline constexpr double kGrowInsertPhi = 0.2;
/// Growth in 100 increments of 50 steps: each increment grows every radius by 0.35% (from
/// (0.2 / 0.57)^(1/3) = 0.705 of full), so an overlap by at most 0.7% of r, which the
/// contacts relax within the increment.
inline constexpr std::uint64_t kGrowSteps = 5000;
inline constexpr int kGrowIncrements = 100;
/// The settling drop [m] from a growth fill whose region tops out at top_m: the gap between
/// kGrowPhi and kBedPhi over the bed's height.
inline double growthDrop_m(double top_m) { return top_m * (1.0 - kGrowPhi / kBedPhi); }
/// The settling's simulated time [s], for plans and ETAs: at least 1.2 times the top spheres'
/// fall (across the growth's gap, or from the top of the rounds' loose region, about Lz + 2.3 h;
/// what the settling waits for anyway), and the creep of a tall bed, which stays above the
/// threshold long after the drop, for a time that grows as the square of the bed's height in
/// dp, as a consolidation's does (docs/experiment.md, "How long a job takes").
double plannedSettle_s(const JobSpec& spec, double dp_m);

struct JobSetup {
  std::shared_ptr<frame::Frame> frame;  ///< the frame, or the orifice plate as a frame
  nlohmann::json frame_info;            ///< as in the result document
  double D_m = 0.0, dp_m = 0.0;
  double frame_volume_m3 = 0.0;
  std::size_t particles = 0;
  GrowthFillSpec growth;  ///< the fill, for FillMethod::Growth
  FrameFillSpec rounds;   ///< the fill, for FillMethod::Rounds
  double z_fill_m = 0.0, z_remove_m = 0.0;
  SimulationConfig config;
  std::size_t plate_wall = 0;  ///< the bottom plate's index in config.walls (Simulation::configWall)
};

/// Builds the frame (CGAL, V_F by Monte Carlo) and sizes the job from it. Refuses (InputError)
/// a job whose sphere count is certainly beyond kMaxParticles before building anything.
JobSetup buildSetup(const JobSpec& spec);

/// Throws InputError when `spheres` exceed kMaxParticles; `what` qualifies the count ("at least ").
void checkParticleCap(double spheres, const std::string& what);

/// The sizes a job will have, from the seed lattice alone (nothing built): N_D exactly; D from
/// Eq. A2 with the frame volume estimated as V_F = kFrameVolumeFactor S a N_D (a the cell's edge,
/// the cube root of its volume); the built frame's D lies within 1% of it
/// (tests/unit/test_cli.cpp, Cli.RunPlanSizesTheJobAndRunRefusesBadJobs).
struct JobSize {
  std::size_t cells = 0;
  double D_m = 0.0, dp_m = 0.0;
  std::size_t particles = 0;
  /// Fewer spheres than any frame of this lattice can give (V_F >= 0 bounds D from above).
  std::size_t particles_at_least = 0;
};
JobSize estimateJobSize(const JobSpec& spec);

/// V_F / (S a N_D) of the paper's jittered lattice (R_m = a/3; the lattice is self-similar, so
/// V_F / V scales as S / a^2), as measured on built frames of many sizes (docs/experiment.md,
/// `--plan`).
inline constexpr double kFrameVolumeFactor = 4.6;

}  // namespace poreflow::engine::experiment
