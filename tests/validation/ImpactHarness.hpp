#pragma once
/// @file ImpactHarness.hpp
/// Runs single impacts through the real engine (SimulationConfig, Simulation::addParticle,
/// step(), particles()) with gravity off, and measures what the validation tests compare:
/// rebound velocities and spin, maximum overlap and force, contact duration, kinetic energy and
/// momentum. Shared by test_normal_impact.cpp and test_oblique_impact.cpp.
#include <cmath>
#include <numbers>

#include "ReferenceIntegrator.hpp"
#include "engine/core/Material.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/ThreadPool.hpp"

namespace poreflow::validation {

namespace eng = poreflow::engine;

/// The paper's particle: E = 1e7 Pa, nu = 0.3, rho = 2000 kg/m^3, dp = 0.3 mm.
inline constexpr double kRadius = 0.15e-3;
inline constexpr double kE = 1e7, kNu = 0.3, kRho = 2000.0;

inline double sphereMass(double r = kRadius) { return kRho * 4.0 / 3.0 * std::numbers::pi * r * r * r; }
/// E* of two like spheres (or a sphere on a wall of the same material), written out:
/// 1/E* = 2 (1 - nu^2)/E.
inline double effectiveModulus() { return 1.0 / (2.0 * (1.0 - kNu * kNu) / kE); }
/// G*: 1/G* = 2 * 2 (2 - nu)(1 + nu)/E.
inline double effectiveShear() { return 1.0 / (2.0 * 2.0 * (2.0 - kNu) * (1.0 + kNu) / kE); }

inline eng::Material paperMaterial(double e, double mu_s = 0.3, double mu_r = 0.0) {
  eng::Material m;
  m.name = "paper";
  m.youngs_modulus_Pa = kE;
  m.poisson_ratio = kNu;
  m.density_kg_m3 = kRho;
  m.restitution = e;
  m.sliding_friction = mu_s;
  m.rolling_friction = mu_r;
  return m;
}

/// Reference contact of a paper sphere with a fixed wall of the same material.
inline ReferenceContact wallContact(double e, bool tensile, double mu_s = 0.0) {
  ReferenceContact c;
  c.e_star_Pa = effectiveModulus();
  c.g_star_Pa = effectiveShear();
  c.r_star_m = kRadius;
  c.m_star_kg = sphereMass();
  c.restitution = e;
  c.mu_s = mu_s;
  c.tensile = tensile;
  c.sphere_radius_m = kRadius;
  c.sphere_mass_kg = sphereMass();
  c.sphere_inertia_kg_m2 = 0.4 * sphereMass() * kRadius * kRadius;
  return c;
}

/// Reference contact of two like paper spheres: R = r/2, m* = m/2.
inline ReferenceContact pairContact(double e, bool tensile) {
  ReferenceContact c = wallContact(e, tensile);
  c.r_star_m = 0.5 * kRadius;
  c.m_star_kg = 0.5 * sphereMass();
  return c;
}

/// What one engine impact produced.
struct EngineImpact {
  double vn_in = 0, vn_out = 0;      ///< normal approach / rebound speed (relative for pairs)
  double vx_out = 0, omega_out = 0;  ///< wall impacts: tangential centre velocity, spin about y
  double vt_out = 0;                 ///< contact-point tangential velocity after, vx - r omega_y
  double delta_max_m = 0, force_max_N = 0;
  double duration_s = 0;  ///< by linear interpolation of the overlap at entry and exit
  long contact_steps = 0;
  double ke_in = 0, ke_out = 0;
  double px_in = 0, px_out = 0;      ///< pair impacts: total momentum along the line of centres
  double normal_impulse_Ns = 0;      ///< sum of F_N dt over the contact
  double abs_normal_impulse_Ns = 0;  ///< sum of |F_N| dt
  // Wall impacts, tangential: per step of contact, with v_t = vx - (r - delta) omega_y.
  double vt_min = 0;       ///< smallest contact-point tangential velocity in contact
  long slide_steps = 0;    ///< steps with |F_t| at the Coulomb cap mu_s |F_N|
  long driving_steps = 0;  ///< steps with F_t v_t > 0 (friction pushing the slip on)
  double restitution() const { return vn_out / vn_in; }
};

inline eng::SimulationConfig impactConfig(const eng::Material& m, double dt, bool tensile) {
  eng::SimulationConfig cfg;
  cfg.materials = {m};
  // A small open box: the neighbour grid spans it, so keep it a few cells wide.
  cfg.box.lo_m = eng::Vec3(-2e-3, -2e-3, -1e-3);
  cfg.box.hi_m = eng::Vec3(4e-3, 2e-3, 2e-3);
  cfg.box.boundary = {eng::Boundary::Open, eng::Boundary::Open, eng::Boundary::Open};
  cfg.gravity_m_per_s2 = eng::Vec3::Zero();
  cfg.dt_s = dt;
  cfg.model.tensile_normal_force = tensile;
  return cfg;
}

/// Sphere (radius kRadius) hitting a fixed wall z = 0 (normal +z) with velocity
/// (vx, 0, -vn) and spin (0, omega_y, 0). dt = Hertz duration at vn / steps_per_contact.
inline EngineImpact runWallImpact(const eng::Material& m, bool tensile, double vn, double vx, double steps_per_contact,
                                  double omega_y = 0.0, bool tangential_dashpot = true) {
  const HertzTheory th = hertzTheory(effectiveModulus(), kRadius, sphereMass(), vn);
  const double dt = th.duration_s / steps_per_contact;
  eng::SimulationConfig cfg = impactConfig(m, dt, tensile);
  cfg.model.tangential_dashpot = tangential_dashpot;
  eng::Wall floor;
  floor.name = "floor";
  floor.point_m = eng::Vec3::Zero();
  floor.normal = eng::Vec3::UnitZ();
  cfg.walls = {floor};
  eng::ThreadPool pool(1);
  eng::Simulation sim(cfg, pool);
  // Start 2.5 steps of free flight above the wall.
  const double z0 = kRadius + 2.5 * vn * dt;
  sim.addParticle(eng::Vec3(0, 0, z0), eng::Vec3(vx, 0, -vn), eng::Vec3(0, omega_y, 0), kRadius, 0);

  EngineImpact r;
  r.vn_in = vn;
  r.ke_in = sim.kineticEnergy();
  double prev_overlap = kRadius - z0, prev_t = 0.0, t_in = -1.0;
  bool in_contact = false;
  const long max_steps = static_cast<long>(50 * steps_per_contact);
  for (long s = 0; s < max_steps; ++s) {
    sim.step();
    const auto& p = sim.particles();
    const double overlap = kRadius - p.z[0];
    const double t = sim.time();
    if (overlap > 0.0) {
      if (!in_contact) t_in = prev_t + (t - prev_t) * (-prev_overlap) / (overlap - prev_overlap);
      in_contact = true;
      ++r.contact_steps;
      r.delta_max_m = std::max(r.delta_max_m, overlap);
      r.force_max_N = std::max(r.force_max_N, p.fz[0]);
      r.normal_impulse_Ns += p.fz[0] * dt;
      r.abs_normal_impulse_Ns += std::abs(p.fz[0]) * dt;
      const double vt = p.vx[0] - (kRadius - overlap) * p.wy[0];
      r.vt_min = r.contact_steps == 1 ? vt : std::min(r.vt_min, vt);
      const double cap = m.sliding_friction * std::abs(p.fz[0]);
      if (cap > 0.0 && std::abs(p.fx[0]) >= cap * (1.0 - 1e-9)) {
        ++r.slide_steps;
        if (p.fx[0] * vt > 0.0) ++r.driving_steps;
      }
    } else if (in_contact) {
      const double t_out = prev_t + (t - prev_t) * prev_overlap / (prev_overlap - overlap);
      r.duration_s = t_out - t_in;
      // No force acts after this step (overlap <= 0, no gravity): the velocities are final.
      r.vn_out = p.vz[0];
      r.vx_out = p.vx[0];
      r.omega_out = p.wy[0];
      r.vt_out = r.vx_out - kRadius * r.omega_out;
      r.ke_out = sim.kineticEnergy();
      return r;
    }
    prev_overlap = overlap;
    prev_t = t;
  }
  r.vn_out = std::nan("");
  return r;
}

/// Two spheres meeting head on along x, each at half the relative speed v.
inline EngineImpact runPairImpact(const eng::Material& m, bool tensile, double v, double steps_per_contact) {
  const HertzTheory th = hertzTheory(effectiveModulus(), 0.5 * kRadius, 0.5 * sphereMass(), v);
  const double dt = th.duration_s / steps_per_contact;
  eng::SimulationConfig cfg = impactConfig(m, dt, tensile);
  eng::ThreadPool pool(1);
  eng::Simulation sim(cfg, pool);
  const double gap = 2.5 * v * dt;
  const double x0 = 1e-3;
  const eng::ParticleId a = sim.addParticle(eng::Vec3(x0 - kRadius - 0.5 * gap, 0, 0), eng::Vec3(0.5 * v, 0, 0),
                                            eng::Vec3::Zero(), kRadius, 0);
  const eng::ParticleId b = sim.addParticle(eng::Vec3(x0 + kRadius + 0.5 * gap, 0, 0), eng::Vec3(-0.5 * v, 0, 0),
                                            eng::Vec3::Zero(), kRadius, 0);
  EngineImpact r;
  r.vn_in = v;
  r.ke_in = sim.kineticEnergy();
  {
    const auto& p = sim.particles();
    r.px_in = p.mass[0] * p.vx[0] + p.mass[1] * p.vx[1];
  }
  double prev_overlap = -gap, prev_t = 0.0, t_in = -1.0;
  bool in_contact = false;
  const long max_steps = static_cast<long>(50 * steps_per_contact);
  for (long s = 0; s < max_steps; ++s) {
    sim.step();
    const auto& p = sim.particles();
    // The store may be re-sorted: find the particles by id.
    const auto ia = *sim.indexOf(a), ib = *sim.indexOf(b);
    const double overlap = 2.0 * kRadius - (p.position(ib) - p.position(ia)).norm();
    const double t = sim.time();
    if (overlap > 0.0) {
      if (!in_contact) t_in = prev_t + (t - prev_t) * (-prev_overlap) / (overlap - prev_overlap);
      in_contact = true;
      ++r.contact_steps;
      r.delta_max_m = std::max(r.delta_max_m, overlap);
      // F_N on b along +x (from a to b) is the repulsive normal force.
      r.force_max_N = std::max(r.force_max_N, p.fx[ib]);
      r.normal_impulse_Ns += p.fx[ib] * dt;
      r.abs_normal_impulse_Ns += std::abs(p.fx[ib]) * dt;
    } else if (in_contact) {
      const double t_out = prev_t + (t - prev_t) * prev_overlap / (prev_overlap - overlap);
      r.duration_s = t_out - t_in;
      r.vn_out = p.vx[ib] - p.vx[ia];
      r.ke_out = sim.kineticEnergy();
      r.px_out = p.mass[ia] * p.vx[ia] + p.mass[ib] * p.vx[ib];
      return r;
    }
    prev_overlap = overlap;
    prev_t = t;
  }
  r.vn_out = std::nan("");
  return r;
}

}  // namespace poreflow::validation
