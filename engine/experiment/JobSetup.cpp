#include "engine/experiment/JobSetup.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/Constants.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/TimeStep.hpp"
#include "engine/frame/FrameVolume.hpp"
#include "engine/frame/VoronoiFrame.hpp"

namespace poreflow::engine::experiment {

using json = nlohmann::json;

namespace {

Material particleMaterial(const JobSpec& s) {
  Material m;
  m.name = "particles";
  m.youngs_modulus_Pa = s.E_Pa;
  m.poisson_ratio = s.nu;
  m.density_kg_m3 = s.rho_p_kg_m3;
  m.restitution = s.e;
  m.sliding_friction = s.mu_s;
  m.rolling_friction = s.mu_r;
  m.validate();
  return m;
}

frame::FrameSpec frameSpecOf(const JobSpec& s) {
  frame::FrameSpec fs;
  fs.box_m = Vec3(s.Lx_m, s.Ly_m, s.Lz_m);
  fs.spacing_x_m = fs.spacing_y_m = fs.spacing_z_m = s.spacing_m;
  fs.mean_section_m2 = s.strut_section_m2;
  fs.mid_to_end_area_ratio = s.strut_taper;
  fs.seed = s.frame_seed;
  fs.periodic_y = true;  // the box is periodic in y
  try {
    fs.validate();
  } catch (const InputError& e) {
    throw InputError(std::string("job spec: ") + e.what());
  }
  return fs;
}

/// Spheres of the settled bed: kBedPhi of the box's pores and the bed above the frame (Eq. A2:
/// the pores hold N_D pi D^3 / 6, whatever the frame's geometry).
double bedSpheres(const JobSpec& s, std::size_t cells, double D_m) {
  const double pores_m3 = static_cast<double>(cells) * kPi * D_m * D_m * D_m / 6.0;
  const double bed_m3 = s.Lx_m * s.Ly_m * s.bed_height_m;
  const double dp = D_m / s.D_over_dp;
  return kBedPhi * (pores_m3 + bed_m3) / sphereVolume(0.5 * dp);
}

}  // namespace

void checkParticleCap(double spheres, const std::string& what) {
  if (spheres > static_cast<double>(kMaxParticles))
    throw InputError("job spec: " + what + std::to_string(std::llround(spheres)) +
                     " spheres (D_over_dp, the box and bed_height_mm together), beyond the " +
                     std::to_string(kMaxParticles) + " one job can run");
}

double plannedSettle_s(const JobSpec& spec, double dp_m) {
  const double drop_m = spec.fill == FillMethod::Growth ? growthDrop_m(spec.Lz_m + spec.bed_height_m)
                                                        : spec.Lz_m + (kBedPhi / kFillPhi) * spec.bed_height_m;
  // t = c (h / dp)^2 sqrt(dp / g), c the mean over the growth fills measured at the paper's
  // scale (docs/experiment.md, "How long a job takes"): the plan of a sweep of them.
  constexpr double kCreep = 0.009;
  const double h = spec.bed_height_m / dp_m;
  const double creep_s = kCreep * h * h * std::sqrt(dp_m / kG_m_per_s2);
  return std::max(1.2 * std::sqrt(2.0 * drop_m / kG_m_per_s2), creep_s);
}

JobSize estimateJobSize(const JobSpec& s) {
  const frame::Lattice lattice = frame::latticeOf(frameSpecOf(s));
  JobSize z;
  z.cells = static_cast<std::size_t>(lattice.cells[0]) * lattice.cells[1] * lattice.cells[2];
  const double V = s.Lx_m * s.Ly_m * s.Lz_m;
  const double a = std::cbrt(V / static_cast<double>(z.cells));
  const double V_F = kFrameVolumeFactor * s.strut_section_m2 * a * static_cast<double>(z.cells);
  const double n = static_cast<double>(z.cells);
  z.D_m = std::cbrt(6.0 * std::max(V - V_F, 0.0) / (kPi * n));
  z.dp_m = z.D_m / s.D_over_dp;
  z.particles = static_cast<std::size_t>(std::llround(bedSpheres(s, z.cells, z.D_m)));
  // With V_F = 0, D is largest and the spheres fewest.
  z.particles_at_least = static_cast<std::size_t>(bedSpheres(s, z.cells, std::cbrt(6.0 * V / (kPi * n))));
  return z;
}

JobSetup buildSetup(const JobSpec& s) {
  checkParticleCap(static_cast<double>(estimateJobSize(s).particles_at_least), "at least ");
  JobSetup u;
  // D comes from the frame built, in both geometries: the orifice job at a given D/dp has the
  // same spheres as the frame job it is compared with.
  auto built = std::make_shared<frame::Frame>(frame::buildVoronoiFrame(frameSpecOf(s)));
  const frame::FrameVolumes vol = frame::measureFrameVolumes(*built, 2000000);
  u.D_m = vol.pore_size_m;
  u.dp_m = u.D_m / s.D_over_dp;
  u.frame_info = {{"cells", vol.cells},
                  {"struts", built->strutCount()},
                  {"strut_length_mm", 1e3 * built->totalStrutLength_m()},
                  {"V_F_mm3", 1e9 * vol.frame_m3},
                  {"V_F_stderr_mm3", 1e9 * vol.frame_stderr_m3},
                  {"D_mm", 1e3 * u.D_m},
                  {"mean_Vp_mm3", 1e9 * vol.mean_pore_m3}};
  const double r = 0.5 * u.dp_m;
  if (s.geometry == Geometry::Frame) {
    u.frame = built;
    u.frame_volume_m3 = vol.frame_m3;
  } else {
    // The plate's bottom face at z = 0 (the outlet plane), its top at one third of dp.
    const double t = u.dp_m / 3.0;
    u.frame = std::make_shared<frame::Frame>();
    u.frame->lo_m = Vec3(0, 0, 0);
    u.frame->hi_m = Vec3(s.Lx_m, s.Ly_m, t);
    u.frame->periodic_y = true;
    u.frame->plates = {{Vec3(0.5 * s.Lx_m, 0.5 * s.Ly_m, t), s.Do_over_dp * u.dp_m, t}};
    u.frame_info["orifice"] = {{"Do_mm", 1e3 * s.Do_over_dp * u.dp_m}, {"thickness_mm", 1e3 * t}};
  }
  const double area = s.Lx_m * s.Ly_m;
  const double bed_volume = area * (s.Lz_m + s.bed_height_m) - u.frame_volume_m3;
  u.particles = static_cast<std::size_t>(std::llround(kBedPhi * bed_volume / sphereVolume(r)));
  checkParticleCap(static_cast<double>(u.particles), "");
  const double frame_top_m = s.geometry == Geometry::Frame ? s.Lz_m : 0.0;
  u.growth.count = u.rounds.count = u.particles;
  u.growth.radius_m = u.rounds.radius_m = r;
  u.growth.frame_top_m = u.rounds.frame_top_m = frame_top_m;
  u.growth.frame_pore_volume_m3 = s.geometry == Geometry::Frame ? area * s.Lz_m - u.frame_volume_m3 : 0.0;
  u.growth.grow_phi = kGrowPhi;
  u.growth.pore_phi = growthPorePhi(s.D_over_dp);
  u.growth.insert_phi = kGrowInsertPhi;
  u.rounds.frame_pore_volume_m3 = area * s.Lz_m - u.frame_volume_m3;
  u.rounds.frame_phi = kBedPhi;
  u.rounds.loose_phi = kFillPhi;
  // The box as tall as a loose fill above the frame: the rounds pour from there, and the
  // re-insertion layers above the bed need the room. (Rounds: as before the growth fill, to the
  // bit, so that its points are those stored with it.)
  u.z_fill_m = s.fill == FillMethod::Rounds
                   ? frameFillTop(u.rounds, 0, area)
                   : frame_top_m + static_cast<double>(u.particles) * sphereVolume(r) / (kFillPhi * area) + 2.0 * r;
  // Open: spheres are removed 3 dp below the outlet and re-inserted on top. With a plate speed the
  // exited spheres ride the plate down and hold the column above them, so they stay: the removal
  // plane lies below the plate's last position, and the exits themselves are re-inserted on top.
  u.z_remove_m = -3.0 * u.dp_m - (s.U0_m_per_s ? *s.U0_m_per_s * s.t_max_s : 0.0);

  SimulationConfig& c = u.config;
  c.materials = {particleMaterial(s)};
  c.box.lo_m = Vec3(0.0, 0.0, u.z_remove_m - 3.0 * u.dp_m);
  c.box.hi_m = Vec3(s.Lx_m, s.Ly_m, u.z_fill_m + 4.0 * u.dp_m);
  c.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Open};
  Wall plate;
  plate.name = "plate";
  plate.point_m = Vec3::Zero();
  plate.normal = Vec3::UnitZ();
  c.walls = {plate};
  u.plate_wall = 0;
  c.dt_s = s.dt_fraction * rayleighTime(r, c.materials[0]);
  u.growth.grow_steps = kGrowSteps;
  u.growth.increments = kGrowIncrements;
  // A sphere drops through a pore (one lattice spacing) in sqrt(2 a / g).
  u.rounds.round_settle_steps = static_cast<std::uint64_t>(std::sqrt(2.0 * s.spacing_m / kG_m_per_s2) / c.dt_s);
  c.skin_m = 0.1 * u.dp_m;
  c.seed = s.packing_seed;
  c.validate();
  return u;
}

}  // namespace poreflow::engine::experiment
