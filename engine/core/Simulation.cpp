#include "engine/core/Simulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/core/Error.hpp"
#include "engine/core/Integrator.hpp"
#include "engine/core/TimeStep.hpp"
#include "engine/core/frame/FrameContact.hpp"

namespace poreflow::engine {

namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

}  // namespace

void SimulationConfig::validate() const {
  if (materials.empty()) throw InputError("materials: at least one material is required");
  if (materials.size() > std::numeric_limits<MaterialIndex>::max()) throw InputError("materials: too many materials");
  for (const auto& m : materials) m.validate();
  box.validate();
  if (box.wall_material >= materials.size()) throw InputError("box: wall_material index out of range");
  for (const auto& w : walls) {
    if (!finite3(w.point_m) || !finite3(w.velocity_m_per_s) || !finite3(w.normal))
      throw InputError("wall '" + w.name + "': point, normal and velocity must be finite");
    if (w.normal.norm() < 1e-12) throw InputError("wall '" + w.name + "': normal must be non-zero");
    if (w.material >= materials.size()) throw InputError("wall '" + w.name + "': material index out of range");
  }
  if (walls.size() > kMaxWalls - 6)
    throw InputError("walls: at most " + std::to_string(kMaxWalls - 6) + " plane walls besides the box's");
  if (!finite3(gravity_m_per_s2)) throw InputError("gravity_m_per_s2 must be finite");
  if (!(std::isfinite(dt_s) && dt_s > 0)) throw InputError("dt_s must be a positive number");
  if (!(std::isfinite(skin_m) && skin_m >= 0)) throw InputError("skin_m must be >= 0");
  if (!(max_overlap_fraction > 0 && max_overlap_fraction <= 1))
    throw InputError("max_overlap_fraction must lie in (0, 1]");
}

Simulation::Simulation(SimulationConfig config, ThreadPool& pool) : m_config(std::move(config)), m_pool(pool) {
  m_config.validate();
  for (auto& w : m_config.walls) w.normal.normalize();
  m_pair_table = PairTable(m_config.materials);
  m_walls = m_config.box.boundaryWalls();
  m_walls.insert(m_walls.end(), m_config.walls.begin(), m_config.walls.end());
  m_contacts = ContactState(m_walls.size());
  m_rng.reseed(m_config.seed);
  for (std::size_t a = 0; a < m_config.materials.size(); ++a)
    for (std::size_t b = 0; b < m_config.materials.size(); ++b)
      m_any_rolling_friction |=
          m_pair_table(static_cast<MaterialIndex>(a), static_cast<MaterialIndex>(b)).rolling_friction > 0.0;
}

ParticleId Simulation::addParticle(const Vec3& p, const Vec3& v, const Vec3& w, double r, MaterialIndex mat) {
  const std::string who = "particle " + std::to_string(m_next_id);
  if (!(std::isfinite(r) && r > 0)) throw InputError(who + ": radius must be a positive number");
  if (mat >= m_config.materials.size()) throw InputError(who + ": material index out of range");
  if (!finite3(p) || !finite3(v) || !finite3(w))
    throw InputError(who + ": position, velocity and omega must be finite");
  const Material& m = m_config.materials[mat];
  const double t_r = rayleighTime(r, m);
  if (m_config.dt_s > t_r) {
    std::ostringstream os;
    os << "dt_s = " << m_config.dt_s << " s exceeds the stability limit for " << who << " (Rayleigh time " << t_r
       << " s for radius " << r << " m); use at most " << kRayleighFraction * t_r << " s";
    throw InputError(os.str());
  }
  invalidateList();
  m_particles.add(m_next_id, p, v, w, r, m.density_kg_m3, mat);
  m_contacts.addParticle();
  return m_next_id++;
}

void Simulation::removeParticles(const std::vector<char>& remove) {
  if (remove.size() != m_particles.size())
    throw std::invalid_argument("removeParticles: mask size differs from particle count");
  invalidateList();
  std::vector<char> keep(remove.size());
  for (std::size_t i = 0; i < remove.size(); ++i) keep[i] = !remove[i];
  m_contacts.compact(keep);
  m_particles.compact(keep);
}

void Simulation::scaleRadii(double factor) {
  if (!(std::isfinite(factor) && factor > 0)) throw InputError("scaleRadii: the factor must be a positive number");
  auto& p = m_particles;
  for (std::size_t i = 0; i < p.size(); ++i)  // all checked before any changes
    if (m_config.dt_s > rayleighTime(p.radius[i] * factor, m_config.materials[p.material[i]]))
      throw InputError("scaleRadii: dt_s exceeds the stability limit of particle " + std::to_string(p.id[i]) +
                       " at radius " + std::to_string(p.radius[i] * factor) + " m");
  for (std::size_t i = 0; i < p.size(); ++i)
    p.setRadius(static_cast<ParticleIndex>(i), p.radius[i] * factor, m_config.materials[p.material[i]].density_kg_m3);
  invalidateList();
  m_forces_valid = false;
}

void Simulation::setFrame(std::shared_ptr<const frame::Frame> frame, MaterialIndex material) {
  if (material >= m_config.materials.size()) throw InputError("frame: material index out of range");
  if (frame && m_config.box.periodic(1) && !frame->periodic_y && frame->strutCount() > 0)
    throw InputError(
        "frame: the box is periodic in y but the frame is not: a particle that wraps "
        "across y would land among the struts of the other face; build the frame "
        "periodic in y (FrameSpec::periodic_y, poreflow frame --periodic-y) or put "
        "walls in y");
  m_frame = std::move(frame);
  m_frame_material = material;
  m_frame_grid.reset();
  m_contacts.setFrame(m_frame != nullptr);
  invalidateList();  // the next step rebuilds, and with it the frame's grid
  m_forces_valid = false;
}

int Simulation::frameContactCount(ParticleIndex i) const { return m_contacts.frameContactCount(i); }

void Simulation::setWallVelocity(std::size_t wall, const Vec3& v) {
  if (wall >= m_walls.size()) throw InputError("setWallVelocity: no wall " + std::to_string(wall));
  if (!finite3(v)) throw InputError("setWallVelocity: velocity must be finite");
  m_walls[wall].velocity_m_per_s = v;
}

std::optional<ParticleIndex> Simulation::indexOf(ParticleId pid) const {
  for (std::size_t i = 0; i < m_particles.size(); ++i)
    if (m_particles.id[i] == pid) return static_cast<ParticleIndex>(i);
  return std::nullopt;
}

double Simulation::kineticEnergy() const {
  const auto& p = m_particles;
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
    const double w2 = p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i];
    e += 0.5 * p.mass[i] * v2 + 0.5 * w2 / p.inv_inertia[i];
  }
  return e;
}

void Simulation::prepare() {
  if (!m_list_valid) rebuild();
  if (!m_forces_valid) {
    computeForces(false, false);
    m_forces_valid = true;
  }
}

void Simulation::invalidateList() {
  m_contacts.detachPairs(m_list, m_particles.id);
  m_list_valid = false;
}

void Simulation::rebuild() {
  auto& p = m_particles;
  const std::size_t n = p.size();
  invalidateList();
  double r_max = 0.0;
  for (double r : p.radius) r_max = std::max(r_max, r);
  if (m_config.skin_m == 0.0 && n > 0) m_config.skin_m = 0.2 * r_max;
  const double cutoff = 2.0 * r_max + m_config.skin_m;
  for (int a = 0; a < 3; ++a)
    if (m_config.box.periodic(a) && m_config.box.length(a) < 2.0 * cutoff) {
      std::ostringstream os;
      os << "box: the periodic length along axis " << a << " (" << m_config.box.length(a)
         << " m) must be at least twice the neighbour cutoff 2 r_max + skin (" << cutoff << " m)";
      throw InputError(os.str());
    }

  // Periodic axes: positions come back into the box here, at the build, not at every step (as
  // LAMMPS does). Between builds a particle moves less than half a skin, so it stays within half
  // a skin of the box, the displacement since the build needs no minimum image, and the drift is
  // a plain loop that vectorises.
  for (int a = 0; a < 3; ++a) {
    if (!m_config.box.periodic(a)) continue;
    double* q = a == 0 ? p.x.data() : a == 1 ? p.y.data() : p.z.data();
    const double lo = m_config.box.lo_m[a], hi = m_config.box.hi_m[a], len = m_config.box.length(a);
    for (std::size_t i = 0; i < n; ++i) {
      if (q[i] >= hi) q[i] -= len;
      else if (q[i] < lo) q[i] += len;
    }
  }

  // Spatial sort: neighbours in memory are neighbours in space.
  const auto order = m_list.cellOrder(m_config.box, cutoff, p.x.data(), p.y.data(), p.z.data(), n);
  bool identity = true;
  for (std::size_t k = 0; k < n && identity; ++k) identity = order[k] == k;
  if (!identity) {
    p.permute(order);
    m_contacts.permute(order);
  }
  ensureFrameGrid(r_max);
  buildFrameNear(p.x.data(), p.y.data(), p.z.data());
  m_list.build(p.x.data(), p.y.data(), p.z.data(), p.radius.data(), n, m_config.box, m_config.skin_m, m_pool);
  m_contacts.attachPairs(m_list, p.id);
  resizeContactArrays();
  m_list_valid = true;
  ++m_rebuilds;
}

double Simulation::drift() {
  std::vector<double> max_d2(static_cast<std::size_t>(m_pool.threads()), 0.0);
  m_pool.parallelFor(m_particles.size(), [&](std::size_t b, std::size_t e, int t) {
    max_d2[static_cast<std::size_t>(t)] =
        driftRange(m_particles, m_list.refX().data(), m_list.refY().data(), m_list.refZ().data(),
                   m_config.gravity_m_per_s2, m_config.dt_s, b, e);
  });
  return *std::max_element(max_d2.begin(), max_d2.end());
}

void Simulation::reportNonFinite(std::size_t i) const {
  std::ostringstream os;
  os << "blow-up at step " << m_step << " (t = " << m_time_s << " s): particle id " << m_particles.id[i]
     << " has a non-finite velocity; likely cause: the time step dt = " << m_config.dt_s
     << " s is too large (it must stay well below the Rayleigh time)";
  throw BlowUpError(os.str());
}

void Simulation::step() {
  prepare();
  const auto t0 = Clock::now();
  const double max_d2 = drift();
  for (auto& w : m_walls) w.point_m += w.velocity_m_per_s * m_config.dt_s;
  m_time_s += m_config.dt_s;
  ++m_step;
  const auto t1 = Clock::now();
  const double half_skin = 0.5 * m_config.skin_m;
  if (!m_list_valid || max_d2 > half_skin * half_skin) rebuild();
  const auto t2 = Clock::now();
  computeForces(true, true);
  const auto t3 = Clock::now();
  m_times.integrate_s += seconds(t0, t1);
  m_times.neighbour_s += seconds(t1, t2);
  m_times.force_s += seconds(t2, t3);
}

void Simulation::ensureFrameGrid(double r_max) {
  const double margin = r_max + m_config.skin_m;
  if (!m_frame || (m_frame_grid && margin <= m_frame_grid_margin_m)) return;
  // Cells a few strut radii wide, parts listed within the largest particle radius and a skin.
  double strut_r = 0.0;
  for (const auto& st : m_frame->struts) strut_r = std::max(strut_r, st.end_radius_m);
  m_frame_grid_margin_m = margin;
  m_frame_grid = std::make_unique<frame::FrameGrid>(*m_frame, std::max(4.0 * strut_r, 2.0 * r_max), margin);
}

void Simulation::buildFrameNear(const double* x, const double* y, const double* z) {
  if (!m_frame) return;
  const std::size_t n = m_particles.size();
  m_frame_near_start.assign(n + 1, 0);
  m_frame_near.clear();
  // Between builds a particle moves less than half a skin (the rebuild rule), the frame not at all.
  const double half_skin = 0.5 * m_config.skin_m;
  // Plates are listed after the struts and nodes, as parts struts + nodes + k, for the spheres
  // within reach of their slab: the others need not test them at every step.
  const auto first_plate = static_cast<std::uint32_t>(m_frame->struts.size() + m_frame->nodes.size());
  for (std::size_t i = 0; i < n; ++i) {
    const double reach = m_particles.radius[i] + half_skin;
    m_frame_grid->partsWithin(Vec3(x[i], y[i], z[i]), reach, m_frame_near);
    for (std::uint32_t k = 0; k < m_frame->plates.size(); ++k)
      if (frame::reachesPlateSlab(m_frame->plates[k], z[i], reach)) m_frame_near.push_back(first_plate + k);
    m_frame_near_start[i + 1] = static_cast<std::uint32_t>(m_frame_near.size());
  }
}

ContactSummary Simulation::contactSummary(ParticleIndex i) const {
  ContactSummary s;
  const auto& p = m_particles;
  const Box& box = m_config.box;
  auto consider = [&](std::size_t a, std::size_t b) {
    double d[3] = {p.x[a] - p.x[b], p.y[a] - p.y[b], p.z[a] - p.z[b]};
    for (int ax = 0; ax < 3; ++ax)
      if (box.periodic(ax)) d[ax] = minimumImage(d[ax], box.length(ax));
    const double overlap = p.radius[a] + p.radius[b] - std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (overlap > 0) {
      ++s.contacts;
      s.max_overlap_m = std::max(s.max_overlap_m, overlap);
    }
  };
  if (m_list_valid) {
    for (PairIndex k = m_list.rowStart()[i]; k < m_list.rowStart()[i + 1]; ++k) consider(i, m_list.neighbours()[k]);
    for (PairIndex m = m_list.transposedStart()[i]; m < m_list.transposedStart()[i + 1]; ++m) {
      const PairIndex k = m_list.transposedPairs()[m];
      // the row particle of pair k: find by binary search on rowStart
      const auto it = std::upper_bound(m_list.rowStart().begin(), m_list.rowStart().end(), k);
      consider(i, static_cast<std::size_t>(it - m_list.rowStart().begin() - 1));
    }
  }
  for (const auto& w : m_walls) {
    const double overlap = p.radius[i] - (p.position(i) - w.point_m).dot(w.normal);
    if (overlap > 0) {
      ++s.contacts;
      s.max_overlap_m = std::max(s.max_overlap_m, overlap);
    }
  }
  return s;
}

Simulation::DynamicState Simulation::dynamicState() const {
  DynamicState s;
  s.rng = m_rng.state();
  s.time_s = m_time_s;
  s.step = m_step;
  s.rebuilds = m_rebuilds;
  s.next_id = m_next_id;
  s.skin_m = m_config.skin_m;
  s.forces_valid = m_forces_valid;
  for (const auto& w : m_walls) {
    s.wall_points.push_back(w.point_m);
    s.wall_velocities.push_back(w.velocity_m_per_s);
  }
  if (m_list_valid) {
    s.ref_x = m_list.refX();
    s.ref_y = m_list.refY();
    s.ref_z = m_list.refZ();
  }
  s.contacts = m_contacts.detached(m_list, m_particles.id);
  s.frame = m_frame;
  s.frame_material = m_frame_material;
  return s;
}

void Simulation::restoreDynamicState(DynamicState s) {
  const std::size_t n = m_particles.size();
  if (s.wall_points.size() != m_walls.size() || s.wall_velocities.size() != m_walls.size())
    throw CheckpointError("checkpoint: wall data does not match the configuration");
  if (s.contacts.particleCount() != n || s.contacts.hasFrame() != (s.frame != nullptr))
    throw CheckpointError("checkpoint: contact history does not match the particles");
  if (s.frame && s.frame_material >= m_config.materials.size())
    throw CheckpointError("checkpoint: frame material index out of range");
  m_rng.setState(s.rng);
  m_time_s = s.time_s;
  m_step = s.step;
  m_rebuilds = s.rebuilds;
  m_next_id = s.next_id;
  m_config.skin_m = s.skin_m;
  m_forces_valid = s.forces_valid;
  for (std::size_t w = 0; w < m_walls.size(); ++w) {
    m_walls[w].point_m = s.wall_points[w];
    m_walls[w].velocity_m_per_s = s.wall_velocities[w];
  }
  m_contacts = std::move(s.contacts);
  m_list_valid = false;
  if (s.frame) {
    m_frame = std::move(s.frame);
    m_frame_material = s.frame_material;
    m_frame_grid.reset();
    double r_max = 0.0;
    for (double r : m_particles.radius) r_max = std::max(r_max, r);
    ensureFrameGrid(r_max);
  }
  if (!s.ref_x.empty() || n == 0) {
    if (s.ref_x.size() != n || s.ref_y.size() != n || s.ref_z.size() != n)
      throw CheckpointError("checkpoint: neighbour reference positions do not match the particles");
    // The list rebuilt from the saved reference positions is the list the run had.
    buildFrameNear(s.ref_x.data(), s.ref_y.data(), s.ref_z.data());
    m_list.build(s.ref_x.data(), s.ref_y.data(), s.ref_z.data(), m_particles.radius.data(), n, m_config.box,
                 m_config.skin_m, m_pool);
    m_contacts.attachPairs(m_list, m_particles.id);
    resizeContactArrays();
    m_list_valid = true;
  }
}

}  // namespace poreflow::engine
