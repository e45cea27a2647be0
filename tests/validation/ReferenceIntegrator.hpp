#pragma once
/// @file ReferenceIntegrator.hpp
/// Independent, accurate integration of the one-contact equations of the paper's contact law
/// (docs/engine.md, "Contact law (paper Appendix B)"), written out here from the formulas and NOT by
/// calling any engine function, so that the impact validation tests compare the engine's
/// velocity-Verlet + discrete-history implementation against a second implementation of the
/// same equations.
///
/// Method: classical fourth-order Runge-Kutta with a fixed step h = t_c / steps_per_contact
/// (default 5e4 steps per Hertz contact duration t_c at the impact speed), contact end located
/// by linear interpolation of the overlap between the last two steps. The right-hand sides
/// contain delta^(1/4) and delta^(1/2) terms whose derivatives are unbounded at delta = 0, so
/// RK4 is not fourth order globally; the steps touching delta = 0 contribute an error of order
/// (h/t_c)^(5/4), ~1e-6 at 5e4 steps. The tests check this by halving h
/// (ReferenceIntegrator.ScaleInvariantAndConverged in test_normal_impact.cpp and
/// ObliqueReference.Converged in test_oblique_impact.cpp). The engine's errors at 100 steps per
/// contact are 1e-4..1e-2, so the reference is effectively exact for the comparisons.
///
/// Conventions (as in the engine): n is the unit normal from the wall (or particle j) to the
/// sphere i, v_n = v_rel . n < 0 while approaching, delta = overlap > 0, F_N > 0 repulsive.
/// The state uses u = d(delta)/dt = -v_n.
#include <algorithm>
#include <cmath>
#include <numbers>

namespace poreflow::validation {

/// beta = -ln e / sqrt(ln^2 e + pi^2)
inline double referenceBeta(double e) {
  const double l = std::log(e);
  return -l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

/// 2 sqrt(5/6), written out rather than taken from the engine.
inline double referenceDampingPrefactor() { return 2.0 * std::sqrt(5.0 / 6.0); }

/// Hertz theory of an undamped head-on impact at approach speed v.
struct HertzTheory {
  double delta_max_m, force_max_N, duration_s;
};
inline HertzTheory hertzTheory(double e_star, double r_star, double m_star, double v) {
  HertzTheory t;
  t.delta_max_m = std::pow(15.0 * m_star * v * v / (16.0 * e_star * std::sqrt(r_star)), 0.4);
  t.force_max_N = 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(t.delta_max_m, 1.5);
  t.duration_s = 2.9432 * t.delta_max_m / v;
  return t;
}

/// Parameters of one contact.
struct ReferenceContact {
  double e_star_Pa;        ///< E*
  double g_star_Pa = 0.0;  ///< G* (oblique only)
  double r_star_m;         ///< R (reduced radius; the sphere radius for a wall)
  double m_star_kg;        ///< m* (the sphere mass for a wall)
  double restitution;      ///< input e, gives beta
  double mu_s = 0.0;       ///< sliding friction (oblique only)
  bool tensile = true;     ///< false: F_N clamped at >= 0
  bool tangential_dashpot = true;
  // Oblique impact of a sphere on a fixed wall only:
  double sphere_radius_m = 0.0;       ///< r (lever arm r - delta)
  double sphere_mass_kg = 0.0;        ///< m
  double sphere_inertia_kg_m2 = 0.0;  ///< I = 2/5 m r^2
};

/// Normal force F_N(delta, u) with u = d(delta)/dt = -v_n:
/// F_N = 4/3 E* sqrt(R) delta^1.5 + eta_N v_n, eta_N = -2 sqrt(5/6) beta sqrt(2 E* sqrt(R delta) m*).
inline double referenceNormalForce(const ReferenceContact& c, double delta, double u) {
  if (delta <= 0.0) return 0.0;
  const double beta = referenceBeta(c.restitution);
  const double k_n = 2.0 * c.e_star_Pa * std::sqrt(c.r_star_m * delta);
  const double elastic = 4.0 / 3.0 * c.e_star_Pa * std::sqrt(c.r_star_m) * std::pow(delta, 1.5);
  const double eta_n = -referenceDampingPrefactor() * beta * std::sqrt(k_n * c.m_star_kg);
  const double v_n = -u;
  double f = elastic + eta_n * v_n;
  if (!c.tensile && f < 0.0) f = 0.0;
  return f;
}

/// Result of a head-on impact.
struct NormalImpactResult {
  double rebound_speed;  ///< |d(delta)/dt| when delta returns to 0
  double restitution;    ///< rebound_speed / impact speed
  double delta_max_m;    ///< largest overlap
  double force_max_N;    ///< largest F_N
  double duration_s;     ///< time from delta = 0 to delta = 0
};

/// Head-on impact: m* d2(delta)/dt2 = -F_N(delta, d(delta)/dt), delta(0) = 0, d(delta)/dt(0) = v.
inline NormalImpactResult integrateNormalImpact(const ReferenceContact& c, double v, double steps_per_contact = 5e4) {
  const HertzTheory th = hertzTheory(c.e_star_Pa, c.r_star_m, c.m_star_kg, v);
  const double h = th.duration_s / steps_per_contact;
  auto acc = [&](double d, double u) { return -referenceNormalForce(c, d, u) / c.m_star_kg; };
  double d = 0.0, u = v, t = 0.0;
  NormalImpactResult r{0.0, 0.0, 0.0, 0.0, 0.0};
  // Safety bound: a damped contact lasts less than ~1.5 t_c of the elastic one at e >= 0.05.
  const long max_steps = static_cast<long>(20.0 * steps_per_contact);
  for (long s = 0; s < max_steps; ++s) {
    const double k1d = u, k1u = acc(d, u);
    const double k2d = u + 0.5 * h * k1u, k2u = acc(d + 0.5 * h * k1d, u + 0.5 * h * k1u);
    const double k3d = u + 0.5 * h * k2u, k3u = acc(d + 0.5 * h * k2d, u + 0.5 * h * k2u);
    const double k4d = u + h * k3u, k4u = acc(d + h * k3d, u + h * k3u);
    const double dn = d + h / 6.0 * (k1d + 2 * k2d + 2 * k3d + k4d);
    const double un = u + h / 6.0 * (k1u + 2 * k2u + 2 * k3u + k4u);
    if (dn <= 0.0 && s > 0) {
      // delta crosses 0 within this step: interpolate linearly (u is smooth there).
      const double frac = d / (d - dn);
      r.duration_s = t + frac * h;
      r.rebound_speed = -(u + frac * (un - u));
      r.restitution = r.rebound_speed / v;
      return r;
    }
    d = dn;
    u = un;
    t += h;
    r.delta_max_m = std::max(r.delta_max_m, d);
    r.force_max_N = std::max(r.force_max_N, referenceNormalForce(c, d, u));
  }
  r.restitution = std::nan("");
  return r;
}

/// Result of an oblique impact of a sphere on a fixed wall.
struct ObliqueImpactResult {
  double vn_out;     ///< rebound normal velocity (> 0, away from the wall)
  double vx_out;     ///< tangential velocity of the centre after the impact
  double omega_out;  ///< spin about the axis n x t (the engine's +y for n = +z, t = +x)
  double vt_out;     ///< contact-point tangential velocity after, vx - r omega
  double duration_s;
  double slide_fraction;    ///< fraction of the contact time spent at the Coulomb cap
  double driving_fraction;  ///< fraction of the contact time at the cap with F_t v_t > 0
  double vt_min;            ///< smallest contact-point tangential velocity during the contact
};

/// 2-D oblique impact of a sphere on a fixed wall with normal +z, moving along +x, spin about y.
/// State: delta, u = d(delta)/dt, vx, omega_y, delta_t. With L = r - delta:
///   v_t = vx - L omega_y                (engine: v - L (omega x n), n = +z)
///   k_T = 8 G* sqrt(R delta), eta_T = -2 sqrt(5/6) beta sqrt(k_T m*)
///   F_t = -k_T delta_t + eta_T v_t, capped at mu_s |F_N|
///   m* u' = -F_N,  m vx' = F_t,  I omega_y' = -L F_t,  delta_t' = v_t
/// and, after each step, the sliding reset |k_T delta_t| = mu_s |F_N| when the spring alone
/// exceeds the cap (the continuous limit of the engine's per-step reset; first order in h,
/// <~1e-5 of the result at the default step, checked by halving h in the tests).
///
/// Caveat, a property of the law itself (not of this integrator): at contact onset the dashpot
/// alone gives |eta_T v_t| / (mu_s |F_N|) -> sqrt(k_T/k_n) (v_t/v_n) / mu_s as delta -> 0
/// (F_N is then all damping). When that exceeds 1 the first step slides and the reset stores
/// delta_t = -(F_cap - eta_T v_t)/k_T ~ delta^(-1/4), which grows without bound as h -> 0; that
/// stored elongation then makes the spring push the contact point forward (friction along the
/// slip) for the first few % of the contact. Where later sliding overwrites it (tan(angle) well
/// above the threshold) the result still converges; near the threshold (about 18-30 degrees for
/// mu_s = 0.3, e = 0.6) it does not converge in h. See test_oblique_impact.cpp.
inline ObliqueImpactResult integrateObliqueImpact(const ReferenceContact& c, double vn_in, double vx_in,
                                                  double omega_in = 0.0, double steps_per_contact = 5e4) {
  const HertzTheory th = hertzTheory(c.e_star_Pa, c.r_star_m, c.m_star_kg, vn_in);
  const double h = th.duration_s / steps_per_contact;
  const double beta = referenceBeta(c.restitution);
  struct S {
    double d, u, vx, w, dt;
  };
  struct Tangential {
    double force, trial, cap, k_t, eta_t, v_t;
  };
  auto tangential = [&](const S& s) {
    Tangential tg{0, 0, 0, 0, 0, 0};
    if (s.d <= 0.0) return tg;
    const double lever = c.sphere_radius_m - s.d;
    tg.v_t = s.vx - lever * s.w;
    tg.k_t = 8.0 * c.g_star_Pa * std::sqrt(c.r_star_m * s.d);
    tg.eta_t = c.tangential_dashpot ? -referenceDampingPrefactor() * beta * std::sqrt(tg.k_t * c.m_star_kg) : 0.0;
    tg.trial = -tg.k_t * s.dt + tg.eta_t * tg.v_t;
    tg.cap = c.mu_s * std::abs(referenceNormalForce(c, s.d, s.u));
    tg.force = std::clamp(tg.trial, -tg.cap, tg.cap);
    return tg;
  };
  auto rhs = [&](const S& s) {
    if (s.d <= 0.0) return S{s.u, 0.0, 0.0, 0.0, 0.0};
    const Tangential tg = tangential(s);
    const double lever = c.sphere_radius_m - s.d;
    return S{s.u, -referenceNormalForce(c, s.d, s.u) / c.m_star_kg, tg.force / c.sphere_mass_kg,
             -lever * tg.force / c.sphere_inertia_kg_m2, tg.v_t};
  };
  auto axpy = [](const S& a, double f, const S& b) {
    return S{a.d + f * b.d, a.u + f * b.u, a.vx + f * b.vx, a.w + f * b.w, a.dt + f * b.dt};
  };
  S s{0.0, vn_in, vx_in, omega_in, 0.0};
  double t = 0.0;
  long sliding_steps = 0, contact_steps = 0, driving_steps = 0;
  double vt_min = vx_in - c.sphere_radius_m * omega_in;
  const long max_steps = static_cast<long>(20.0 * steps_per_contact);
  for (long k = 0; k < max_steps; ++k) {
    const S k1 = rhs(s);
    const S k2 = rhs(axpy(s, 0.5 * h, k1));
    const S k3 = rhs(axpy(s, 0.5 * h, k2));
    const S k4 = rhs(axpy(s, h, k3));
    S n = s;
    n.d += h / 6.0 * (k1.d + 2 * k2.d + 2 * k3.d + k4.d);
    n.u += h / 6.0 * (k1.u + 2 * k2.u + 2 * k3.u + k4.u);
    n.vx += h / 6.0 * (k1.vx + 2 * k2.vx + 2 * k3.vx + k4.vx);
    n.w += h / 6.0 * (k1.w + 2 * k2.w + 2 * k3.w + k4.w);
    n.dt += h / 6.0 * (k1.dt + 2 * k2.dt + 2 * k3.dt + k4.dt);
    if (n.d <= 0.0 && k > 0) {
      const double frac = s.d / (s.d - n.d);
      ObliqueImpactResult r;
      r.duration_s = t + frac * h;
      r.vn_out = -(s.u + frac * (n.u - s.u));
      r.vx_out = s.vx + frac * (n.vx - s.vx);
      r.omega_out = s.w + frac * (n.w - s.w);
      r.vt_out = r.vx_out - c.sphere_radius_m * r.omega_out;
      r.slide_fraction = contact_steps > 0 ? double(sliding_steps) / double(contact_steps) : 0.0;
      r.driving_fraction = contact_steps > 0 ? double(driving_steps) / double(contact_steps) : 0.0;
      r.vt_min = vt_min;
      return r;
    }
    // Sliding reset (Coulomb): the stored elongation gives exactly the capped force.
    const Tangential tg = tangential(n);
    if (n.d > 0.0) {
      ++contact_steps;
      vt_min = std::min(vt_min, tg.v_t);
      if (std::abs(tg.k_t * n.dt) > tg.cap) {
        ++sliding_steps;
        if (tg.force * tg.v_t > 0.0) ++driving_steps;
        n.dt = std::copysign(tg.cap / tg.k_t, n.dt);
      }
    }
    s = n;
    t += h;
  }
  const double nan = std::nan("");
  return ObliqueImpactResult{nan, nan, nan, nan, 0.0, 0.0, 0.0, nan};
}

}  // namespace poreflow::validation
