#include "engine/Simulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/Error.hpp"
#include "engine/Integrator.hpp"
#include "engine/TimeStep.hpp"

namespace poreflow::engine {

namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

/// The first offending contact a thread saw, for a deterministic error message.
struct OverlapViolation {
  bool found = false;
  ParticleIndex i = 0;
  long j = -1;  ///< particle index, or -(wall + 2) for a wall
  double overlap_m = 0.0;
  double radius_m = 0.0;
};

}  // namespace

void SimulationConfig::validate() const {
  if (materials.empty()) throw InputError("materials: at least one material is required");
  if (materials.size() > std::numeric_limits<MaterialIndex>::max())
    throw InputError("materials: too many materials");
  for (const auto& m : materials) m.validate();
  box.validate();
  if (box.wall_material >= materials.size())
    throw InputError("box: wall_material index out of range");
  for (const auto& w : walls) {
    if (!finite3(w.point_m) || !finite3(w.velocity_m_per_s) || !finite3(w.normal))
      throw InputError("wall '" + w.name + "': point, normal and velocity must be finite");
    if (w.normal.norm() < 1e-12) throw InputError("wall '" + w.name + "': normal must be non-zero");
    if (w.material >= materials.size())
      throw InputError("wall '" + w.name + "': material index out of range");
  }
  if (walls.size() > kMaxWalls - 6)
    throw InputError("walls: at most " + std::to_string(kMaxWalls - 6) + " plane walls besides the box's");
  if (!finite3(gravity_m_per_s2)) throw InputError("gravity_m_per_s2 must be finite");
  if (!(std::isfinite(dt_s) && dt_s > 0)) throw InputError("dt_s must be a positive number");
  if (!(std::isfinite(skin_m) && skin_m >= 0)) throw InputError("skin_m must be >= 0");
  if (!(max_overlap_fraction > 0 && max_overlap_fraction <= 1))
    throw InputError("max_overlap_fraction must lie in (0, 1]");
}

Simulation::Simulation(SimulationConfig config, ThreadPool& pool)
    : m_config(std::move(config)), m_pool(pool) {
  m_config.validate();
  for (auto& w : m_config.walls) w.normal.normalize();
  m_pair_table = PairTable(m_config.materials);
  m_walls = m_config.box.boundaryWalls();
  m_walls.insert(m_walls.end(), m_config.walls.begin(), m_config.walls.end());
  m_rng.reseed(m_config.seed);
  for (std::size_t a = 0; a < m_config.materials.size(); ++a)
    for (std::size_t b = 0; b < m_config.materials.size(); ++b)
      m_any_rolling_friction |= m_pair_table(static_cast<MaterialIndex>(a), static_cast<MaterialIndex>(b)).rolling_friction > 0.0;
}

ParticleId Simulation::addParticle(const Vec3& p, const Vec3& v, const Vec3& w, double r,
                                   MaterialIndex mat) {
  const std::string who = "particle " + std::to_string(m_next_id);
  if (!(std::isfinite(r) && r > 0)) throw InputError(who + ": radius must be a positive number");
  if (mat >= m_config.materials.size()) throw InputError(who + ": material index out of range");
  if (!finite3(p) || !finite3(v) || !finite3(w))
    throw InputError(who + ": position, velocity and omega must be finite");
  const Material& m = m_config.materials[mat];
  const double t_r = rayleighTime(r, m);
  if (m_config.dt_s > t_r) {
    std::ostringstream os;
    os << "dt_s = " << m_config.dt_s << " s exceeds the stability limit for " << who
       << " (Rayleigh time " << t_r << " s for radius " << r << " m); use at most "
       << kRayleighFraction * t_r << " s";
    throw InputError(os.str());
  }
  if (m_list_valid) {
    m_pending_history = m_list.collectHistory(m_particles.id);
    m_list_valid = false;
  }
  m_particles.add(m_next_id, p, v, w, r, m.density_kg_m3, mat);
  m_wall_history.resize(m_particles.size() * m_walls.size(), Vec3::Zero());
  return m_next_id++;
}

void Simulation::removeParticles(const std::vector<char>& remove) {
  if (remove.size() != m_particles.size())
    throw std::invalid_argument("removeParticles: mask size differs from particle count");
  if (m_list_valid) {
    m_pending_history = m_list.collectHistory(m_particles.id);
    m_list_valid = false;
  }
  std::vector<char> keep(remove.size());
  for (std::size_t i = 0; i < remove.size(); ++i) keep[i] = !remove[i];
  const std::size_t nw = m_walls.size();
  std::size_t out = 0;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) {
      for (std::size_t w = 0; w < nw; ++w) m_wall_history[out * nw + w] = m_wall_history[i * nw + w];
      ++out;
    }
  m_wall_history.resize(out * nw);
  m_particles.compact(keep);
}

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

void Simulation::rebuild() {
  auto& p = m_particles;
  const std::size_t n = p.size();
  if (m_list_valid) m_pending_history = m_list.collectHistory(p.id);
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

  // Spatial sort: neighbours in memory are neighbours in space.
  const auto grid = NeighbourList::makeGrid(m_config.box, cutoff);
  const auto order = NeighbourList::cellOrder(grid, p.x.data(), p.y.data(), p.z.data(), n);
  bool identity = true;
  for (std::size_t k = 0; k < n && identity; ++k) identity = order[k] == k;
  if (!identity) {
    p.permute(order);
    const std::size_t nw = m_walls.size();
    std::vector<Vec3> wh(m_wall_history.size());
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t w = 0; w < nw; ++w) wh[k * nw + w] = m_wall_history[order[k] * nw + w];
    m_wall_history.swap(wh);
  }
  m_list.build(p.x.data(), p.y.data(), p.z.data(), p.radius.data(), n, m_config.box,
               m_config.skin_m, m_pool);
  m_list.restoreHistory(m_pending_history, p.id);
  m_pending_history.clear();
  resizeContactArrays();
  m_list_valid = true;
  ++m_rebuilds;
}

void Simulation::resizeContactArrays() {
  const std::size_t pairs = m_list.pairCount(), n = m_particles.size();
  // "Touched at the last evaluation" is unknown after a rebuild or restore: 1 makes the next
  // evaluation clear any history that is left.
  m_pair_contact.assign(pairs, 1);
  m_pair_rolling_capacity.resize(pairs);
  m_slot_contact.assign(pairs, 0);
  m_slot_force.resize(pairs);
  m_slot_torque.resize(pairs);
  m_slot_capacity.resize(pairs);
  m_slot_rolling.resize(pairs);
  m_inv_rolling_capacity.assign(n, 0.0);
  m_own_capacity.resize(n);
  m_predicted_omega.resize(n);
  m_rolling_own.resize(n);
  m_wall_rolling_capacity.assign(n * m_walls.size(), 0.0);
  m_wall_contacts.assign(n, ~0u);
}

void Simulation::computeForces(bool update_history, bool close_step) {
  auto& p = m_particles;
  const std::size_t n = p.size();
  const double dt = m_config.dt_s;
  const auto& model = m_config.model;
  const double frac = m_config.max_overlap_fraction;
  const Box& box = m_config.box;
  const bool per[3] = {box.periodic(0), box.periodic(1), box.periodic(2)};
  const double len[3] = {box.length(0), box.length(1), box.length(2)};
  const auto& row = m_list.rowStart();
  const auto& nbr = m_list.neighbours();
  const auto& slot = m_list.transposedSlot();
  auto& hist = m_list.history();
  const int threads = m_pool.threads();
  std::vector<OverlapViolation> violation(static_cast<std::size_t>(threads));
  m_nonfinite.assign(static_cast<std::size_t>(threads), n);

  // Pass 1, per row particle i: normal and tangential laws of every listed pair (i, j). The i side
  // is summed here in row order; the j side (force and torque on j) goes to the pair arrays.
  m_pool.parallelFor(n, [&](std::size_t b, std::size_t e, int t) {
    OverlapViolation& bad = violation[static_cast<std::size_t>(t)];
    contact::ContactPoint c;
    for (std::size_t i = b; i < e; ++i) {
      const double xi = p.x[i], yi = p.y[i], zi = p.z[i], ri = p.radius[i];
      const double mi = p.mass[i];
      const MaterialIndex mat_i = p.material[i];
      c.velocity_i = Vec3(p.vx[i], p.vy[i], p.vz[i]);
      c.omega_i = Vec3(p.wx[i], p.wy[i], p.wz[i]);
      Vec3 f_i = Vec3::Zero(), t_i = Vec3::Zero();
      double capacity_i = 0.0;
      for (PairIndex k = row[i]; k < row[i + 1]; ++k) {
        const ParticleIndex j = nbr[k];
        double d[3] = {xi - p.x[j], yi - p.y[j], zi - p.z[j]};
        for (int a = 0; a < 3; ++a)
          if (per[a]) d[a] = minimumImage(d[a], len[a]);
        const double rj = p.radius[j];
        const double sum_r = ri + rj;
        const double d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if (d2 >= sum_r * sum_r) {
          // The history can only be non-zero if the pair touched at the last evaluation.
          if (m_pair_contact[k]) {
            if (update_history) {
              hist[k].setZero();
              m_pair_contact[k] = 0;
            } else {
              m_pair_rolling_capacity[k] = 0.0;  // flag kept: the history is still to clear
            }
          }
          m_slot_contact[slot[k]] = 0;
          continue;
        }
        const double dist = std::sqrt(d2);
        const double overlap = sum_r - dist;
        if (overlap > frac * std::min(ri, rj) && !bad.found)
          bad = {true, static_cast<ParticleIndex>(i), static_cast<long>(j), overlap, std::min(ri, rj)};
        const double inv_dist = 1.0 / dist;
        c.normal = Vec3(d[0] * inv_dist, d[1] * inv_dist, d[2] * inv_dist);
        c.overlap_m = overlap;
        c.reduced_radius_m = ri * rj / sum_r;
        c.effective_mass_kg = mi * p.mass[j] / (mi + p.mass[j]);
        c.lever_i_m = ri - 0.5 * overlap;
        c.lever_j_m = rj - 0.5 * overlap;
        c.velocity_j = Vec3(p.vx[j], p.vy[j], p.vz[j]);
        c.omega_j = Vec3(p.wx[j], p.wy[j], p.wz[j]);
        Vec3 h = hist[k];
        const PairProperties& pp = m_pair_table(mat_i, p.material[j]);
        const auto res = contact::evaluateContact(pp, model, c, dt, h);
        if (update_history) hist[k] = h;
        f_i += res.force_i;
        t_i += res.torque_i;
        const double capacity = pp.rolling_friction *
                                std::abs(res.normal_force_N) * c.reduced_radius_m;
        m_pair_rolling_capacity[k] = capacity;
        capacity_i += capacity;
        m_pair_contact[k] = 1;
        const PairIndex m = slot[k];  // scattered writes here, sequential reads in pass 2
        m_slot_force[m] = res.force_i;
        m_slot_torque[m] = res.torque_j;
        m_slot_capacity[m] = capacity;
        m_slot_contact[m] = 1;
      }
      p.fx[i] = f_i.x(); p.fy[i] = f_i.y(); p.fz[i] = f_i.z();
      p.tx[i] = t_i.x(); p.ty[i] = t_i.y(); p.tz[i] = t_i.z();
      m_own_capacity[i] = capacity_i;
    }
  });

  // Pass 2, per particle: add the pairs in which it is the second particle, then the walls, in
  // a fixed order, so that the sum does not depend on the thread count; sum rolling capacities.
  const auto& tstart = m_list.transposedStart();
  const std::size_t nw = m_walls.size();
  const bool rolling = m_any_rolling_friction;
  m_pool.parallelFor(n, [&](std::size_t b, std::size_t e, int t) {
    OverlapViolation& bad = violation[static_cast<std::size_t>(t)];
    contact::ContactPoint c;
    c.lever_j_m = 0.0;
    c.omega_j.setZero();
    for (std::size_t i = b; i < e; ++i) {
      Vec3 f(p.fx[i], p.fy[i], p.fz[i]), tq(p.tx[i], p.ty[i], p.tz[i]);
      double capacity = m_own_capacity[i];  // summed rolling capacity mu_r |F_N| R of i's contacts
      for (PairIndex m = tstart[i]; m < tstart[i + 1]; ++m) {
        if (m_slot_contact[m]) {
          f -= m_slot_force[m];
          tq += m_slot_torque[m];
          capacity += m_slot_capacity[m];
        }
      }
      const double ri = p.radius[i];
      const Vec3 xi(p.x[i], p.y[i], p.z[i]);
      const std::uint32_t touched_before = m_wall_contacts[i];
      std::uint32_t wall_contacts = 0;
      for (std::size_t w = 0; w < nw; ++w) {
        const Wall& wall = m_walls[w];
        const double overlap = ri - (xi - wall.point_m).dot(wall.normal);
        if (overlap <= 0.0) {
          // The history can only be non-zero if the particle touched this wall last time.
          if (touched_before >> w & 1u) {
            if (update_history) {
              m_wall_history[i * nw + w].setZero();
            } else {  // bit kept: the history is still to clear
              wall_contacts |= 1u << w;
              m_wall_rolling_capacity[i * nw + w] = 0.0;
            }
          }
          continue;
        }
        Vec3& wh = m_wall_history[i * nw + w];
        wall_contacts |= 1u << w;
        if (overlap > frac * ri && !bad.found)
          bad = {true, static_cast<ParticleIndex>(i), -static_cast<long>(w) - 2, overlap, ri};
        c.normal = wall.normal;
        c.overlap_m = overlap;
        c.reduced_radius_m = ri;
        c.effective_mass_kg = p.mass[i];
        c.lever_i_m = ri - overlap;
        c.velocity_i = Vec3(p.vx[i], p.vy[i], p.vz[i]);
        c.velocity_j = wall.velocity_m_per_s;
        c.omega_i = Vec3(p.wx[i], p.wy[i], p.wz[i]);
        Vec3 h = wh;
        const PairProperties& pp = m_pair_table(p.material[i], wall.material);
        const auto res = contact::evaluateContact(pp, model, c, dt, h);
        if (update_history) wh = h;
        f += res.force_i;
        tq += res.torque_i;
        const double cap_w = pp.rolling_friction * std::abs(res.normal_force_N) * ri;
        m_wall_rolling_capacity[i * nw + w] = cap_w;
        capacity += cap_w;
      }
      m_wall_contacts[i] = wall_contacts;
      if (rolling) {
        // Passes 3 and 4 read omega* only of particles with a rolling contact.
        m_inv_rolling_capacity[i] = capacity > 0.0 ? 1.0 / capacity : 0.0;
        if (capacity > 0.0)
          m_predicted_omega[i] = Vec3(p.wx[i], p.wy[i], p.wz[i]) + (dt * p.inv_inertia[i]) * tq;
      }
      p.fx[i] = f.x(); p.fy[i] = f.y(); p.fz[i] = f.z();
      p.tx[i] = tq.x(); p.ty[i] = tq.y(); p.tz[i] = tq.z();
      if (close_step && !rolling) closeStep(i, t);
    }
  });

  if (rolling) applyRollingTorques(close_step);

  const OverlapViolation* worst = nullptr;
  for (const auto& v : violation)
    if (v.found && (!worst || v.i < worst->i)) worst = &v;
  if (worst) {
    std::ostringstream os;
    os << "blow-up at step " << m_step << " (t = " << m_time_s << " s): particle id "
       << p.id[worst->i] << " overlaps ";
    if (worst->j >= 0) os << "particle id " << p.id[static_cast<std::size_t>(worst->j)];
    else os << "wall '" << m_walls[static_cast<std::size_t>(-worst->j - 2)].name << "'";
    os << " by " << worst->overlap_m << " m, " << 100.0 * worst->overlap_m / worst->radius_m
       << "% of its radius (limit " << 100.0 * frac
       << "%); likely cause: the time step dt = " << dt
       << " s is too large for the impact speeds, or particles were placed overlapping";
    throw BlowUpError(os.str());
  }
  for (std::size_t b : m_nonfinite)
    if (b != n) reportNonFinite(b);
}

void Simulation::applyRollingTorques(bool close_step) {
  // Passes 3 and 4: the rolling torque of every contact from the spins the particles would reach
  // this step under all their other torques (RollingCdt.hpp), gathered in a fixed order.
  auto& p = m_particles;
  const std::size_t n = p.size();
  const double dt = m_config.dt_s;
  const auto& row = m_list.rowStart();
  const auto& nbr = m_list.neighbours();
  const auto& slot = m_list.transposedSlot();
  const auto& predicted = m_predicted_omega;
  m_pool.parallelFor(n, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      Vec3 m_i = Vec3::Zero();
      if (m_inv_rolling_capacity[i] == 0.0) {  // no contact with rolling friction
        m_rolling_own[i] = m_i;
        continue;
      }
      const Vec3 w_i = predicted[i];
      for (PairIndex k = row[i]; k < row[i + 1]; ++k) {
        if (!m_pair_contact[k]) continue;
        const double cap = m_pair_rolling_capacity[k];
        if (cap == 0.0) continue;  // pass 4 reads the slot only where the capacity is positive
        const ParticleIndex j = nbr[k];
        const double share = cap * std::min(m_inv_rolling_capacity[i], m_inv_rolling_capacity[j]);
        const double stop_gain = share / ((p.inv_inertia[i] + p.inv_inertia[j]) * dt);
        const Vec3 m = contact::rollingTorqueCdt(cap, w_i - predicted[j], stop_gain);
        m_slot_rolling[slot[k]] = m;
        m_i += m;
      }
      m_rolling_own[i] = m_i;
    }
  });
  const auto& tstart = m_list.transposedStart();
  const std::size_t nw = m_walls.size();
  m_pool.parallelFor(n, [&](std::size_t b, std::size_t e, int t) {
    for (std::size_t i = b; i < e; ++i) {
      if (m_inv_rolling_capacity[i] == 0.0) {  // no contact with rolling friction
        if (close_step) closeStep(i, t);
        continue;
      }
      Vec3 m = m_rolling_own[i];
      for (PairIndex q = tstart[i]; q < tstart[i + 1]; ++q)
        if (m_slot_contact[q] && m_slot_capacity[q] > 0.0) m -= m_slot_rolling[q];
      const Vec3& w_i = predicted[i];
      for (std::uint32_t mask = m_wall_contacts[i]; mask != 0; mask &= mask - 1) {
        const std::size_t w = static_cast<std::size_t>(__builtin_ctz(mask));
        const double cap = m_wall_rolling_capacity[i * nw + w];
        if (cap == 0.0) continue;
        const double stop_gain = cap * m_inv_rolling_capacity[i] / (p.inv_inertia[i] * dt);
        m += contact::rollingTorqueCdt(cap, w_i, stop_gain);
      }
      p.tx[i] += m.x(); p.ty[i] += m.y(); p.tz[i] += m.z();
      if (close_step) closeStep(i, t);
    }
  });
}

double Simulation::drift() {
  auto& p = m_particles;
  const double dt = m_config.dt_s, half = 0.5 * dt;
  const Vec3 g = m_config.gravity_m_per_s2;
  const Box& box = m_config.box;
  const bool per[3] = {box.periodic(0), box.periodic(1), box.periodic(2)};
  const double lo[3] = {box.lo_m.x(), box.lo_m.y(), box.lo_m.z()};
  const double hi[3] = {box.hi_m.x(), box.hi_m.y(), box.hi_m.z()};
  const double len[3] = {box.length(0), box.length(1), box.length(2)};
  const auto& rx = m_list.refX();
  const auto& ry = m_list.refY();
  const auto& rz = m_list.refZ();
  std::vector<double> max_d2(static_cast<std::size_t>(m_pool.threads()), 0.0);
  m_pool.parallelFor(p.size(), [&](std::size_t b, std::size_t e, int t) {
    double local = 0.0;
    double* pos[3] = {p.x.data(), p.y.data(), p.z.data()};
    const double* ref[3] = {rx.data(), ry.data(), rz.data()};
    for (std::size_t i = b; i < e; ++i) {
      halfKick(p, i, g, half);
      p.x[i] += p.vx[i] * dt;
      p.y[i] += p.vy[i] * dt;
      p.z[i] += p.vz[i] * dt;
      double d2 = 0.0;
      for (int a = 0; a < 3; ++a) {
        double& q = pos[a][i];
        if (per[a]) {
          if (q >= hi[a]) q -= len[a];
          else if (q < lo[a]) q += len[a];
        }
        double d = q - ref[a][i];
        if (per[a]) d = minimumImage(d, len[a]);
        d2 += d * d;
      }
      local = std::max(local, d2);
    }
    max_d2[static_cast<std::size_t>(t)] = local;
  });
  return *std::max_element(max_d2.begin(), max_d2.end());
}

void Simulation::closeStep(std::size_t i, int thread) {
  auto& p = m_particles;
  halfKick(p, i, m_config.gravity_m_per_s2, 0.5 * m_config.dt_s);
  // One test per particle catches NaN or Inf in any velocity component (positions follow from
  // velocities; a sum of finite values that overflows is also a blow-up).
  const double s = p.vx[i] + p.vy[i] + p.vz[i] + p.wx[i] + p.wy[i] + p.wz[i];
  auto& bad = m_nonfinite[static_cast<std::size_t>(thread)];
  if (!std::isfinite(s) && bad == p.size()) bad = i;
}

void Simulation::reportNonFinite(std::size_t i) const {
  std::ostringstream os;
  os << "blow-up at step " << m_step << " (t = " << m_time_s << " s): particle id "
     << m_particles.id[i] << " has a non-finite velocity; likely cause: the time step dt = "
     << m_config.dt_s << " s is too large (it must stay well below the Rayleigh time)";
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
    for (PairIndex k = m_list.rowStart()[i]; k < m_list.rowStart()[i + 1]; ++k)
      consider(i, m_list.neighbours()[k]);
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

Simulation::RawState Simulation::rawState() const {
  RawState s;
  s.time_s = m_time_s;
  s.step = m_step;
  s.rebuilds = m_rebuilds;
  s.next_id = m_next_id;
  s.skin_m = m_config.skin_m;
  s.forces_valid = m_forces_valid;
  if (m_list_valid) {
    s.ref_x = m_list.refX();
    s.ref_y = m_list.refY();
    s.ref_z = m_list.refZ();
    s.pair_history = m_list.collectHistory(m_particles.id);
  } else {
    s.pair_history = m_pending_history;
  }
  s.wall_history = m_wall_history;
  for (const auto& w : m_walls) {
    s.wall_points.push_back(w.point_m);
    s.wall_velocities.push_back(w.velocity_m_per_s);
  }
  return s;
}

void Simulation::restoreRawState(const RawState& s) {
  const std::size_t n = m_particles.size();
  if (s.wall_points.size() != m_walls.size() || s.wall_velocities.size() != m_walls.size() ||
      s.wall_history.size() != n * m_walls.size())
    throw CheckpointError("checkpoint: wall data does not match the configuration");
  m_time_s = s.time_s;
  m_step = s.step;
  m_rebuilds = s.rebuilds;
  m_next_id = s.next_id;
  m_config.skin_m = s.skin_m;
  m_forces_valid = s.forces_valid;
  m_wall_history = s.wall_history;
  for (std::size_t w = 0; w < m_walls.size(); ++w) {
    m_walls[w].point_m = s.wall_points[w];
    m_walls[w].velocity_m_per_s = s.wall_velocities[w];
  }
  if (!s.ref_x.empty() || n == 0) {
    if (s.ref_x.size() != n || s.ref_y.size() != n || s.ref_z.size() != n)
      throw CheckpointError("checkpoint: neighbour reference positions do not match the particles");
    // The list rebuilt from the saved reference positions is the list the run had.
    m_list.build(s.ref_x.data(), s.ref_y.data(), s.ref_z.data(), m_particles.radius.data(), n,
                 m_config.box, m_config.skin_m, m_pool);
    m_list.restoreHistory(s.pair_history, m_particles.id);
    resizeContactArrays();
    m_list_valid = true;
  } else {
    m_pending_history = s.pair_history;
    m_list_valid = false;
  }
}

}  // namespace poreflow::engine
