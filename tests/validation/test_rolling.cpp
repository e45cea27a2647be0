// Validation: one sphere on a plane floor, in real Simulations, against the closed forms of the
// paper's contact law with the constant directional torque (CDT) rolling resistance.
//
// Set-up: one sphere of the paper's material (E = 1e7 Pa, nu = 0.3, rho = 2000 kg/m^3,
// dp = 0.3 mm, e = 0.6, mu_s = 0.3, mu_r as stated) on a floor Wall z = 0 (normal +z) of the same
// material, open box far away, gravity 9.81 m/s^2 (along -z, or tilted for the incline), dt =
// 2.32e-6 s (0.2 Rayleigh time). The sphere starts at its equilibrium Hertz overlap
// delta_eq = (3 m g_n / (4 E* sqrt(r)))^(2/3) (about 1.4e-4 r), so it neither bounces nor sinks.
//
// Closed forms (rigid sphere, point contact; m, r, I = 2/5 m r^2, N = m g on the floor, R = r for
// a wall). The sphere moves along +x; rolling without slip is v = omega_y r.
//
// Sliding phase (slip s = v - omega r > 0): the friction force is at the Coulomb cap, opposing
// the slip, and the rolling torque opposes the spin (once there is one):
//     m v'     = -mu_s m g                      ->  v(t)       = v0 - mu_s g t
//     I omega' =  mu_s m g r - mu_r m g r       ->  omega(t) r = (5/2)(mu_s - mu_r) g t
// (for mu_r >= mu_s the friction torque cannot overcome the rolling resistance, the spin stays
// zero: omega' = 0; the CDT guard must hold it there). The slip decreases at the constant rate
// g (mu_s + (5/2) max(mu_s - mu_r, 0)) and vanishes at
//     t_s = v0 / (g (mu_s + (5/2) max(mu_s - mu_r, 0))),
// for mu_r = 0: t_s = 2 v0 / (7 mu_s g); at that moment
//     v_s = v0 - mu_s g t_s   (mu_r = 0: v_s = 5/7 v0),   x_s = v0 t_s - 1/2 mu_s g t_s^2.
// Rolling phase (s = 0, static friction F unknown): m v' = F, I omega' = -F r - mu_r m g r,
// v' = r omega'  ->  (m + I/r^2) v' = -mu_r m g  ->  v' = -(5/7) mu_r g, with |F| = (5/7) mu_r m g,
// below mu_s m g, so no slip returns. It lasts v_s / ((5/7) mu_r g) and covers
//     x_r = v_s^2 / (2 (5/7) mu_r g);   total stopping distance x_s + x_r.
// Starting in pure rolling (v = omega r at t = 0) the sphere stops after v0^2 / (2 (5/7) mu_r g).
// On an incline of angle theta (gravity tilted by theta, down-slope +x), rolling without slip:
//     m a = m g sin(theta) + F, I alpha = -F r - mu_r m g cos(theta) r
//     -> a = (5/7) g (sin(theta) - mu_r cos(theta)) if tan(theta) > mu_r; at rest otherwise
//        (the rolling torque needed to hold, F r = m g sin(theta) r, is below mu_r m g cos(theta) r,
//        and the friction needed, m g sin(theta), below mu_s m g cos(theta)).
//
// Why the simulated sphere differs from the rigid closed forms, and the tolerances:
// - the Hertz overlap (delta_eq ~ 1.4e-4 r) shortens the lever of the friction torque to r - delta:
//   relative effects ~1e-4;
// - the tangential spring: at the end of sliding the friction force must drop from mu_s m g to
//   (5/7) mu_r m g through the spring, k_t = 8 G* sqrt(r delta) ~ 16 N/m; the contact-point
//   oscillation has a period 2 pi sqrt(m/(3.5 k_t)) ~ 1.4e-4 s, about 1% of t_s (~1e-2 s), and is
//   damped within a few periods (beta of e = 0.6). During sliding the force sits at the cap and the
//   closed form holds to rounding. The slip while rolling stays below 1e-3 of v.
//   The spring transient shifts the speed by ~ dF / (m omega_t) ~ 5e-5 m/s (1e-3 of v_s) at most.
// - the discrete step: velocity Verlet is exact for constant forces; the transition and stop
//   instants are located to within a step (2.3e-6 s, 2e-4 of t_s) by linear interpolation.
// Expected deviations are thus a few 1e-4 (the measured ones: docs/validation.md, "What the tests
// measured"; the spin-up sees the lever r - delta). Tolerances: sliding deceleration 0.1%, spin-up
// 0.2%, transition time and speed 0.5% (speed relative to v0), rolling deceleration 0.2%,
// stopping time and distance 0.5%: a few times the budget above, and far below what a modelling
// error gives (R = r/2 for the wall, a torque on the wrong lever, a missing 2/5 in I, the rolling
// torque acting in the sliding phase with the wrong sign: 10% or more).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <optional>
#include <ostream>
#include <vector>

#include "engine/core/Material.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/TimeStep.hpp"

using namespace poreflow::engine;

namespace {

constexpr double kRadius = 1.5e-4;  // dp = 0.3 mm
constexpr double kDt = 2.32e-6;     // 0.2 Rayleigh time for dp = 0.3 mm
constexpr double kG = 9.81;
constexpr double kRho = 2000.0;

double sphereMass() { return kRho * 4.0 / 3.0 * std::numbers::pi * std::pow(kRadius, 3); }

Material paperMaterial(double mu_s, double mu_r) {
  Material m;
  m.name = "paper";
  m.youngs_modulus_Pa = 1e7;
  m.poisson_ratio = 0.3;
  m.density_kg_m3 = kRho;
  m.restitution = 0.6;
  m.sliding_friction = mu_s;
  m.rolling_friction = mu_r;
  return m;
}

/// Hertz overlap that carries the weight component m g_n: 4/3 E* sqrt(r) delta^(3/2) = m g_n.
double equilibriumOverlap(const Material& m, double g_normal) {
  const PairProperties pp = mixMaterials(m, m);
  return std::pow(3.0 * sphereMass() * g_normal / (4.0 * pp.effective_modulus_Pa * std::sqrt(kRadius)), 2.0 / 3.0);
}

/// One sphere on the floor z = 0, gravity tilted by `tilt` about y (down-slope is +x).
struct SphereOnFloor {
  ThreadPool pool{1};
  std::unique_ptr<Simulation> sim;
  double delta_eq = 0.0;

  SphereOnFloor(double mu_s, double mu_r, double tilt_rad, double vx0, double spin_ratio,
                const contact::ModelSwitches& model = {}, std::optional<Vec3> omega = std::nullopt) {
    SimulationConfig c;
    c.model = model;
    c.materials = {paperMaterial(mu_s, mu_r)};
    c.box.lo_m = Vec3(-2e-3, -1e-3, -1e-3);
    c.box.hi_m = Vec3(1.2e-2, 1e-3, 2e-3);
    c.box.boundary = {Boundary::Open, Boundary::Open, Boundary::Open};
    Wall floor;
    floor.name = "floor";
    floor.point_m = Vec3::Zero();
    floor.normal = Vec3::UnitZ();
    c.walls = {floor};
    c.gravity_m_per_s2 = kG * Vec3(std::sin(tilt_rad), 0.0, -std::cos(tilt_rad));
    c.dt_s = kDt;
    sim = std::make_unique<Simulation>(c, pool);
    delta_eq = equilibriumOverlap(c.materials[0], kG * std::cos(tilt_rad));
    // spin_ratio 1: rolling without slip at the contact point, v = omega (r - delta).
    const double wy0 = spin_ratio * vx0 / (kRadius - delta_eq);
    sim->addParticle(Vec3(0.0, 0.0, kRadius - delta_eq), Vec3(vx0, 0.0, 0.0), omega.value_or(Vec3(0.0, wy0, 0.0)),
                     kRadius, 0);
  }
};

/// The state after each step (index 0: the initial state).
struct Trace {
  std::vector<double> t, x, z, vx, vz, wx, wy, wz;

  void record(const Simulation& s) {
    const auto& p = s.particles();
    t.push_back(s.time());
    x.push_back(p.x[0]);
    z.push_back(p.z[0]);
    vx.push_back(p.vx[0]);
    vz.push_back(p.vz[0]);
    wx.push_back(p.wx[0]);
    wy.push_back(p.wy[0]);
    wz.push_back(p.wz[0]);
  }
  std::size_t size() const { return t.size(); }
  /// Contact-point slip velocity v_x - omega_y (r - delta), delta = r - z.
  double slip(std::size_t k) const { return vx[k] - wy[k] * z[k]; }
  std::size_t indexAt(double time) const {
    std::size_t k = static_cast<std::size_t>(std::llround(time / kDt));
    return std::min(k, size() - 1);
  }
};

Trace runFor(Simulation& sim, double duration_s) {
  Trace tr;
  tr.record(sim);
  const auto steps = static_cast<std::uint64_t>(std::ceil(duration_s / kDt));
  for (std::uint64_t s = 0; s < steps; ++s) {
    sim.step();
    tr.record(sim);
  }
  return tr;
}

/// Least-squares slope of y(t) over trace indices [a, b).
double slope(const std::vector<double>& t, const std::vector<double>& y, std::size_t a, std::size_t b) {
  double st = 0, sy = 0, stt = 0, sty = 0;
  const double n = static_cast<double>(b - a);
  for (std::size_t k = a; k < b; ++k) {
    st += t[k];
    sy += y[k];
  }
  const double tm = st / n, ym = sy / n;
  for (std::size_t k = a; k < b; ++k) {
    stt += (t[k] - tm) * (t[k] - tm);
    sty += (t[k] - tm) * (y[k] - ym);
  }
  return sty / stt;
}

/// First k >= from with f(k) <= 0, and the interpolated crossing time; npos if none.
template <class F>
std::pair<std::size_t, double> firstCrossing(const Trace& tr, std::size_t from, F f) {
  for (std::size_t k = std::max<std::size_t>(from, 1); k < tr.size(); ++k) {
    const double a = f(k - 1), b = f(k);
    if (b <= 0.0 && a > 0.0) {
      const double frac = a / (a - b);
      return {k, tr.t[k - 1] + frac * (tr.t[k] - tr.t[k - 1])};
    }
  }
  return {std::string::npos, 0.0};
}

double lerp(const std::vector<double>& y, std::size_t k, double t_cross, const Trace& tr) {
  const double frac = (t_cross - tr.t[k - 1]) / (tr.t[k] - tr.t[k - 1]);
  return y[k - 1] + frac * (y[k] - y[k - 1]);
}

/// Closed forms of the constant-torque model for a sphere launched without spin.
struct LaunchClosedForm {
  double a_slide, omega_dot, t_s, v_s, x_s, a_roll, t_stop, x_stop;
  LaunchClosedForm(double mu_s, double mu_r, double v0) {
    a_slide = -mu_s * kG;
    omega_dot = 2.5 * std::max(mu_s - mu_r, 0.0) * kG / kRadius;
    t_s = v0 / (mu_s * kG + omega_dot * kRadius);
    v_s = v0 + a_slide * t_s;
    x_s = v0 * t_s + 0.5 * a_slide * t_s * t_s;
    a_roll = -5.0 / 7.0 * mu_r * kG;
    t_stop = mu_r > 0 ? t_s + v_s / -a_roll : INFINITY;
    x_stop = mu_r > 0 ? x_s + v_s * v_s / (2.0 * -a_roll) : INFINITY;
  }
};

struct LaunchCase {
  double mu_s, mu_r, v0;
};
// Readable parameters in test listings (and so in ctest's test names).
void PrintTo(const LaunchCase& c, std::ostream* os) {
  *os << "mu_s " << c.mu_s << ", mu_r " << c.mu_r << ", v0 " << c.v0 << " m/s";
}

class SlidingToRolling : public ::testing::TestWithParam<LaunchCase> {};

}  // namespace

// A sphere launched along x without spin slides, spins up, rolls, and (mu_r > 0) stops, as the
// closed forms above say.
TEST_P(SlidingToRolling, MatchesTheConstantTorqueClosedForms) {
  const LaunchCase lc = GetParam();
  const LaunchClosedForm cf(lc.mu_s, lc.mu_r, lc.v0);
  SphereOnFloor setup(lc.mu_s, lc.mu_r, 0.0, lc.v0, 0.0);
  Simulation& sim = *setup.sim;
  const double z0 = kRadius - setup.delta_eq;
  const double duration = lc.mu_r > 0 ? cf.t_stop + 0.02 : 2.5 * cf.t_s;
  const Trace tr = runFor(sim, duration);
  const double lever = kRadius - setup.delta_eq;

  // Normal direction: started at the equilibrium overlap, the sphere stays there.
  double dz_max = 0.0;
  for (std::size_t k = 0; k < tr.size(); ++k) dz_max = std::max(dz_max, std::abs(tr.z[k] - z0));
  EXPECT_LT(dz_max, 0.01 * setup.delta_eq) << "the sphere bounced or sank";

  // Sliding phase, fitted over its middle 80%.
  const std::size_t s_lo = tr.indexAt(0.1 * cf.t_s), s_hi = tr.indexAt(0.9 * cf.t_s);
  const double a_slide = slope(tr.t, tr.vx, s_lo, s_hi);
  const double wdot = slope(tr.t, tr.wy, s_lo, s_hi);
  // Expected spin-up with the simulated lever (friction torque mu_s N (r - delta)); the rolling
  // torque mu_r N r with R = r.
  const double wdot_expected =
      std::max(lc.mu_s * lever - lc.mu_r * kRadius, 0.0) * sphereMass() * kG / (0.4 * sphereMass() * kRadius * kRadius);
  EXPECT_NEAR(a_slide, cf.a_slide, 0.001 * std::abs(cf.a_slide));
  EXPECT_NEAR(wdot, wdot_expected, 0.002 * std::max(std::abs(wdot_expected), 2.5 * lc.mu_s * kG / kRadius));
  EXPECT_NEAR(wdot_expected, cf.omega_dot, 1e-3 * 2.5 * lc.mu_s * kG / kRadius);

  std::printf(
      "  mu_s %.2f mu_r %.2f v0 %.3f: sliding a = %.5f m/s^2 (closed form %.5f), "
      "omega' = %.1f rad/s^2 (closed form %.1f)\n",
      lc.mu_s, lc.mu_r, lc.v0, a_slide, cf.a_slide, wdot, cf.omega_dot);

  // Transition: the slip crosses zero (with mu_r >= mu_s it does so at rest).
  const auto [k_s, t_s] = firstCrossing(tr, 1, [&](std::size_t k) { return tr.slip(k); });
  ASSERT_NE(k_s, std::string::npos) << "the slip never vanished";
  const double v_s = lerp(tr.vx, k_s, t_s, tr);
  EXPECT_NEAR(t_s, cf.t_s, 0.005 * cf.t_s);
  EXPECT_NEAR(v_s, cf.v_s, 0.005 * lc.v0);
  std::printf(
      "  transition t_s = %.6f s (closed form %.6f, rel %.2e), v_s = %.6f m/s (closed "
      "form %.6f, rel to v0 %.2e)\n",
      t_s, cf.t_s, t_s / cf.t_s - 1, v_s, cf.v_s, (v_s - cf.v_s) / lc.v0);

  if (cf.v_s > 1e-3 * lc.v0) {
    // Rolling without slip after the transition, once the spring has taken up the force change.
    const double t_after = t_s + 0.1 * cf.t_s;
    const double t_end = lc.mu_r > 0 ? t_s + 0.95 * (cf.t_stop - cf.t_s) : duration;
    double worst_slip = 0.0;
    for (std::size_t k = tr.indexAt(t_after); k < tr.indexAt(t_end); ++k)
      worst_slip = std::max(worst_slip, std::abs(tr.slip(k)) / tr.vx[k]);
    EXPECT_LT(worst_slip, 1e-3) << "omega r differs from v while rolling";

    if (lc.mu_r == 0.0) {
      // Rolls on at 5/7 v0 for ever.
      const std::size_t k_end = tr.size() - 1;
      EXPECT_NEAR(tr.vx[k_end], 5.0 / 7.0 * lc.v0, 0.005 * lc.v0);
      EXPECT_NEAR(tr.wy[k_end] * kRadius, 5.0 / 7.0 * lc.v0, 0.005 * lc.v0);
      const double a_roll = slope(tr.t, tr.vx, tr.indexAt(t_after), k_end);
      EXPECT_LT(std::abs(a_roll), 1e-3 * lc.mu_s * kG) << "decelerates without rolling resistance";
      std::printf(
          "  rolling: v = %.6f m/s, omega r = %.6f m/s (closed form 5/7 v0 = %.6f), "
          "worst slip/v %.1e, a = %.2e m/s^2\n",
          tr.vx[k_end], tr.wy[k_end] * kRadius, 5.0 / 7.0 * lc.v0, worst_slip, a_roll);
    } else {
      const std::size_t r_lo = tr.indexAt(t_s + 0.1 * (cf.t_stop - cf.t_s));
      const std::size_t r_hi = tr.indexAt(t_s + 0.9 * (cf.t_stop - cf.t_s));
      const double a_roll = slope(tr.t, tr.vx, r_lo, r_hi);
      EXPECT_NEAR(a_roll, cf.a_roll, 0.002 * std::abs(cf.a_roll));
      std::printf(
          "  rolling: a = %.5f m/s^2 (closed form -(5/7) mu_r g = %.5f, rel %.2e), worst "
          "slip/v %.1e\n",
          a_roll, cf.a_roll, a_roll / cf.a_roll - 1, worst_slip);
    }
  }

  if (lc.mu_r > 0) {
    const auto [k_stop, t_stop] = firstCrossing(tr, k_s > 1 ? k_s - 1 : 1, [&](std::size_t k) { return tr.vx[k]; });
    ASSERT_NE(k_stop, std::string::npos) << "never stopped";
    const double x_stop = lerp(tr.x, k_stop, t_stop, tr);
    EXPECT_NEAR(t_stop, cf.t_stop, 0.005 * cf.t_stop);
    EXPECT_NEAR(x_stop, cf.x_stop, 0.005 * cf.x_stop);
    // And it stays stopped: the final position is the stopping point, no creep, no spin.
    const std::size_t k_end = tr.size() - 1;
    EXPECT_NEAR(tr.x[k_end], x_stop, 1e-4 * kRadius);
    EXPECT_LT(std::abs(tr.vx[k_end]), 1e-6 * lc.v0);
    EXPECT_LT(std::abs(tr.wy[k_end]) * kRadius, 1e-6 * lc.v0);
    std::printf(
        "  stop: t = %.6f s (closed form %.6f, rel %.2e), x = %.4e m (closed form %.4e, "
        "rel %.2e); at the end v = %.1e m/s, omega r = %.1e m/s, creep %.1e m\n",
        t_stop, cf.t_stop, t_stop / cf.t_stop - 1, x_stop, cf.x_stop, x_stop / cf.x_stop - 1, tr.vx[k_end],
        tr.wy[k_end] * kRadius, tr.x[k_end] - x_stop);
  }
}

INSTANTIATE_TEST_SUITE_P(Launch, SlidingToRolling,
                         ::testing::Values(LaunchCase{0.3, 0.0, 0.1},  // the classic 2 v0/(7 mu_s g), 5/7 v0
                                           LaunchCase{0.3, 0.1, 0.1},  // slide, then roll to rest
                                           LaunchCase{0.3, 0.2, 0.15},
                                           LaunchCase{0.3, 0.3, 0.1}),  // paper: mu_r = mu_s, slides unspun to rest
                         [](const ::testing::TestParamInfo<LaunchCase>& param_info) {
                           const auto& c = param_info.param;
                           return "mus" + std::to_string(static_cast<int>(std::lround(c.mu_s * 100))) + "_mur" +
                                  std::to_string(static_cast<int>(std::lround(c.mu_r * 100))) + "_v" +
                                  std::to_string(static_cast<int>(std::lround(c.v0 * 1000))) + "mm_s";
                         });

namespace {
struct RollCase {
  double mu_r, v0;
};
void PrintTo(const RollCase& c, std::ostream* os) { *os << "mu_r " << c.mu_r << ", v0 " << c.v0 << " m/s"; }
class RollingResistance : public ::testing::TestWithParam<RollCase> {};
}  // namespace

// Starting in pure rolling, the sphere decelerates at (5/7) mu_r g without slipping and stops
// after v0^2 / (2 (5/7) mu_r g).
TEST_P(RollingResistance, DeceleratesAtFiveSeventhsMuRG) {
  const RollCase rc = GetParam();
  const double mu_s = 0.3;
  const double a = 5.0 / 7.0 * rc.mu_r * kG;
  const double t_stop = rc.v0 / a, x_stop = rc.v0 * rc.v0 / (2.0 * a);
  SphereOnFloor setup(mu_s, rc.mu_r, 0.0, rc.v0, 1.0);
  Simulation& sim = *setup.sim;
  const Trace tr = runFor(sim, t_stop + 0.02);

  // The spring builds up the rolling-phase friction (5/7) mu_r m g within a few contact periods.
  double worst_slip = 0.0;
  for (std::size_t k = tr.indexAt(0.05 * t_stop); k < tr.indexAt(0.95 * t_stop); ++k)
    worst_slip = std::max(worst_slip, std::abs(tr.slip(k)) / tr.vx[k]);
  EXPECT_LT(worst_slip, 1e-3);

  const double a_fit = slope(tr.t, tr.vx, tr.indexAt(0.1 * t_stop), tr.indexAt(0.9 * t_stop));
  const double alpha_fit = slope(tr.t, tr.wy, tr.indexAt(0.1 * t_stop), tr.indexAt(0.9 * t_stop));
  EXPECT_NEAR(a_fit, -a, 0.002 * a);
  EXPECT_NEAR(alpha_fit * kRadius, -a, 0.002 * a);

  const auto [k_stop, t_cross] = firstCrossing(tr, 1, [&](std::size_t k) { return tr.vx[k]; });
  ASSERT_NE(k_stop, std::string::npos) << "never stopped";
  const double x_cross = lerp(tr.x, k_stop, t_cross, tr) - tr.x[0];
  EXPECT_NEAR(t_cross, t_stop, 0.005 * t_stop);
  EXPECT_NEAR(x_cross, x_stop, 0.005 * x_stop);
  const std::size_t k_end = tr.size() - 1;
  EXPECT_NEAR(tr.x[k_end] - tr.x[0], x_cross, 1e-4 * kRadius) << "creeps after stopping";
  EXPECT_LT(std::abs(tr.wy[k_end]) * kRadius, 1e-6 * rc.v0);
  std::printf(
      "  mu_r %.2f v0 %.3f: a = %.5f m/s^2 (closed form %.5f, rel %.2e), r alpha = %.5f; "
      "stop t = %.6f s (closed form %.6f, rel %.2e), distance %.5e m (closed form %.5e, "
      "rel %.2e); worst slip/v %.1e\n",
      rc.mu_r, rc.v0, a_fit, -a, -a_fit / a - 1, alpha_fit * kRadius, t_cross, t_stop, t_cross / t_stop - 1, x_cross,
      x_stop, x_cross / x_stop - 1, worst_slip);
}

INSTANTIATE_TEST_SUITE_P(Roll, RollingResistance,
                         ::testing::Values(RollCase{0.3, 0.1}, RollCase{0.1, 0.1}, RollCase{0.3, 0.05}),
                         [](const ::testing::TestParamInfo<RollCase>& param_info) {
                           return "mur" + std::to_string(static_cast<int>(std::lround(param_info.param.mu_r * 100))) +
                                  "_v" + std::to_string(static_cast<int>(std::lround(param_info.param.v0 * 1000))) +
                                  "mm_s";
                         });

namespace {
class RestOnIncline : public ::testing::TestWithParam<double> {};
}  // namespace

// A sphere put at rest on a slight incline (tan(theta) < mu_r < ... and < mu_s) stays at rest:
// no creep, and no spin chatter: the CDT torque, applied at full strength to a contact at rest,
// would reverse the spin each step by mu_r N r dt / I (~0.1 rad/s here); the guard must keep
// omega at rounding level. Stepped one step at a time, omega checked after every step.
TEST_P(RestOnIncline, StaysAtRestWithoutSpinChatter) {
  const double theta = GetParam() * std::numbers::pi / 180.0;
  const double mu_s = 0.3, mu_r = 0.3;
  ASSERT_LT(std::tan(theta), mu_r);
  SphereOnFloor setup(mu_s, mu_r, theta, 0.0, 0.0);
  Simulation& sim = *setup.sim;
  const double m = sphereMass(), inertia = 0.4 * m * kRadius * kRadius;
  const double chatter = mu_r * m * kG * std::cos(theta) * kRadius * kDt / inertia;  // rad/s
  // The tangential spring carries m g sin(theta): stretch F / k_t, k_t = 8 G* sqrt(r delta).
  const PairProperties pp = mixMaterials(sim.config().materials[0], sim.config().materials[0]);
  const double k_t = 8.0 * pp.effective_shear_Pa * std::sqrt(kRadius * setup.delta_eq);
  const double stretch = m * kG * std::sin(theta) / k_t;

  const Vec3 x0 = sim.particles().position(0);
  const auto steps = static_cast<std::uint64_t>(std::ceil(0.2 / kDt));
  double w_max = 0.0, prev = 0.0, disp_max = 0.0;
  std::uint64_t flips = 0;
  const double noise = 1e-9 * chatter;  // below this omega is rounding noise, not a spin
  for (std::uint64_t s = 0; s < steps; ++s) {
    sim.step();
    const Vec3 w = sim.particles().omega(0);
    const double wy = w.y();
    w_max = std::max(w_max, w.norm());
    if (std::abs(wy) > noise && std::abs(prev) > noise && (wy > 0) != (prev > 0)) ++flips;
    prev = wy;
    disp_max = std::max(disp_max, (sim.particles().position(0) - x0).norm());
  }
  const Vec3 v_end = sim.particles().velocity(0);
  std::printf(
      "  theta %.1f deg: max |omega| = %.2e rad/s (full-strength chatter would be %.2e), "
      "sign flips above %.0e rad/s: %llu; max displacement %.2e m (spring stretch %.2e m, "
      "%.1e r); final |v| = %.1e m/s\n",
      GetParam(), w_max, chatter, noise, static_cast<unsigned long long>(flips), disp_max, stretch, disp_max / kRadius,
      v_end.norm());
  EXPECT_EQ(flips, 0u) << "spin chatter";
  EXPECT_LT(w_max, 1e-6 * chatter);
  // Settling into the stretched spring moves the centre by ~stretch (plus the normal
  // equilibrium, which it starts at); free rolling would cover (5/7) g sin(theta) t^2 / 2 ~ mm.
  EXPECT_LT(disp_max, 3.0 * stretch + 1e-6 * kRadius);
  EXPECT_LT(v_end.norm(), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Incline, RestOnIncline, ::testing::Values(2.0, 5.0),
                         [](const ::testing::TestParamInfo<double>& param_info) {
                           return std::to_string(static_cast<int>(param_info.param)) + "deg";
                         });

// The control for the rest test: where tan(theta) > mu_r the same sphere rolls down without slip
// at a = (5/7) g (sin(theta) - mu_r cos(theta)) (mu_r = 0: (5/7) g sin(theta)).
TEST(RollDownIncline, AcceleratesAsTheClosedFormWhenTanThetaExceedsMuR) {
  const double theta = 5.0 * std::numbers::pi / 180.0;
  for (double mu_r : {0.0, 0.02}) {
    SphereOnFloor setup(0.3, mu_r, theta, 0.0, 0.0);
    const double duration = 0.05;
    const Trace tr = runFor(*setup.sim, duration);
    const double a = 5.0 / 7.0 * kG * (std::sin(theta) - mu_r * std::cos(theta));
    const double a_fit = slope(tr.t, tr.vx, tr.indexAt(0.1 * duration), tr.size());
    double worst_slip = 0.0;
    for (std::size_t k = tr.indexAt(0.1 * duration); k < tr.size(); ++k)
      worst_slip = std::max(worst_slip, std::abs(tr.slip(k)) / tr.vx[k]);
    EXPECT_NEAR(a_fit, a, 0.002 * a) << "mu_r " << mu_r;
    EXPECT_LT(worst_slip, 1e-3) << "mu_r " << mu_r;
    std::printf(
        "  theta 5 deg, mu_r %.2f: a = %.5f m/s^2 (closed form %.5f, rel %.2e), worst "
        "slip/v %.1e\n",
        mu_r, a_fit, a, a_fit / a - 1, worst_slip);
  }
}

// The rolling switches that reproduce LIGGGHTS's cdt (docs/engine.md, Model switches), on a sphere
// resting at its equilibrium overlap (N = m g exactly, so the elastic and the total normal force
// agree) on the floor.
namespace {

constexpr double kTwistRate = 2.5 * 0.3 * kG / kRadius;  // mu_r m g r / (2/5 m r^2), mu_r 0.3

}  // namespace

// Spinning about the floor's normal at w0: the paper's xi_R is the whole relative spin, so the
// torque mu_r m g r brakes the twist at the constant rate 5/2 mu_r g / r (49,050 rad/s^2) and the
// guard holds it at rest after t = w0 / rate; LIGGGHTS removes the normal part, and a pure twist
// then feels no torque at all (the contact point does not slip: omega x n = 0), so w_z stays w0
// exactly. Tolerance 0.2% on the rate: the contact is static (no slip, no tangential force), so
// the only departure is the Hertz lever's 1e-4.
TEST(RollingSwitches, TwistIsBrakedAtTheClosedFormRateUnlessOnlyRollingIsResisted) {
  const double w0 = 20.0, t_stop = w0 / kTwistRate;
  for (const bool resists_twist : {true, false}) {
    contact::ModelSwitches model;
    model.rolling_resists_twist = resists_twist;
    SphereOnFloor s(0.3, 0.3, 0.0, 0.0, 0.0, model, Vec3(0.0, 0.0, w0));
    Trace tr;
    tr.record(*s.sim);
    for (int k = 0; k < static_cast<int>(2.0 * t_stop / kDt); ++k) {
      s.sim->step();
      tr.record(*s.sim);
    }
    const std::size_t k_half = static_cast<std::size_t>(0.5 * t_stop / kDt);
    const double rate = (tr.wz[0] - tr.wz[k_half]) / tr.t[k_half];
    std::printf("rolling_resists_twist %d: twist rate %.6g rad/s^2 (closed form %.6g or 0), w_z at 2 t_stop %.3g\n",
                resists_twist, rate, kTwistRate, tr.wz.back());
    if (resists_twist) {
      EXPECT_NEAR(rate, kTwistRate, 2e-3 * kTwistRate);
      EXPECT_LT(std::abs(tr.wz.back()), 1e-9 * w0);  // held at rest by the guard
    } else {
      for (const double wz : tr.wz) ASSERT_EQ(wz, w0);
    }
  }
}

// Without the guard the constant torque acts at full strength whenever the spin is not zero. A
// resting sphere given a tiny spin (1e-3 rad/s, far below one step's braking) then carries the
// whole mu_r F_N r every step, the tangential spring fighting it, and never comes to rest; with
// the guard the rolling torque is only what stops the spin, and the sphere rests. The rolling
// torque is read off the particle's torque less the tangential force's, -(r - delta) n x F_t
// (n = +z, F_t the force's horizontal part): exact to rounding.
TEST(RollingSwitches, WithoutTheGuardARestingSphereCarriesTheFullRollingTorqueEveryStep) {
  for (const bool guard : {true, false}) {
    contact::ModelSwitches model;
    model.rolling_guard = guard;
    SphereOnFloor s(0.3, 0.3, 0.0, 0.0, 0.0, model, Vec3(0.0, 1e-3, 0.0));
    double least = 1e300, most = 0.0, spin = 0.0;
    for (int k = 0; k < 200; ++k) {
      s.sim->step();
      const auto& p = s.sim->particles();
      const double lever = p.z[0];  // r - delta
      const Vec3 rolling(p.tx[0] - lever * p.fy[0], p.ty[0] + lever * p.fx[0], p.tz[0]);
      const double ratio = rolling.norm() / (0.3 * p.fz[0] * kRadius);
      if (k >= 100) {
        least = std::min(least, ratio);
        most = std::max(most, ratio);
        spin = std::max(spin, Vec3(p.wx[0], p.wy[0], p.wz[0]).norm());
      }
    }
    std::printf("rolling_guard %d: |M_R| / (mu_r F_N r) in [%.3g, %.3g] over steps 100-200, |w| up to %.3g rad/s\n",
                guard, least, most, spin);
    if (guard) {  // it holds only the tangential spring's remnant of the first steps (docs/validation.md)
      EXPECT_LT(most, 1e-4);
      EXPECT_LT(spin, 1e-15);
    } else {
      EXPECT_NEAR(least, 1.0, 1e-9);
      EXPECT_NEAR(most, 1.0, 1e-9);
      EXPECT_GT(spin, 1e-5);
    }
  }
}
