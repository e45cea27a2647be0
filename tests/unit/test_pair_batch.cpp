// The batch pair kernel (engine/core/contact/PairBatch.hpp) against the scalar law of
// ContactLaw.hpp: every instruction-set path (SimdPath.hpp) must give the scalar law's bits, for
// the paper's law and for LIGGGHTS's switches, sticking and sliding, approaching and parting;
// and a whole run must be the same on every path.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "engine/core/Material.hpp"
#include "engine/core/SimdPath.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/contact/ContactLaw.hpp"
#include "engine/core/contact/PairBatch.hpp"
#include "tests/unit/StirredPour.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::contact;

namespace {

constexpr double kDt = 2.3e-6;

/// What the scalar law gives for slot q of `b` (the inputs), as Simulation's pair loop computed
/// it before the batch kernel: the reference the kernel must reproduce.
struct Scalar {
  Vec3 force, torque_i, torque_j, history;
  double capacity, overlap;
};

Scalar scalarLaw(const PairBatch& b, std::size_t q, const ModelSwitches& law) {
  const double ri = b.ri[q], rj = b.rj[q], sum_r = ri + rj;
  const double d2 = b.dx[q] * b.dx[q] + b.dy[q] * b.dy[q] + b.dz[q] * b.dz[q];
  const double dist = std::sqrt(d2), overlap = sum_r - dist, inv_dist = 1.0 / dist;
  ContactPoint c;
  c.normal = Vec3(b.dx[q] * inv_dist, b.dy[q] * inv_dist, b.dz[q] * inv_dist);
  c.overlap_m = overlap;
  c.reduced_radius_m = ri * rj / sum_r;
  c.effective_mass_kg = b.mi[q] * b.mj[q] / (b.mi[q] + b.mj[q]);
  c.lever_i_m = ri - 0.5 * overlap;
  c.lever_j_m = rj - 0.5 * overlap;
  c.velocity_i = Vec3(b.dvx[q], b.dvy[q], b.dvz[q]);  // v_j = 0: the batch holds v_i - v_j
  c.velocity_j = Vec3::Zero();
  c.omega_i = Vec3(b.wix[q], b.wiy[q], b.wiz[q]);
  c.omega_j = Vec3(b.wjx[q], b.wjy[q], b.wjz[q]);
  PairProperties pp{b.e_star[q], b.g_star[q], b.beta[q], b.mu_s[q], b.mu_r[q], b.eta_t_factor[q]};
  Vec3 h(b.hx[q], b.hy[q], b.hz[q]);
  const ContactResult r = evaluateContact(pp, law, c, kDt, h);
  const double rolling_force = r.rolling_normal_force_N;
  return {r.force_i, r.torque_i, r.torque_j, h, pp.rolling_friction * rolling_force * c.reduced_radius_m, overlap};
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// A batch of random touching pairs of the paper's spheres: overlaps up to 3% of dp, relative
/// speeds up to 0.5 m/s either way, spins, and springs from none to several times the Coulomb
/// limit, so that sticking, sliding and tensile contacts all occur.
PairBatch randomBatch(std::mt19937_64& rng, std::size_t size) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  const PairProperties pp = mixMaterials(Material{}, Material{});
  PairBatch b;
  b.size = size;
  for (std::size_t q = 0; q < size; ++q) {
    b.ri[q] = 1.5e-4 * (0.8 + 0.4 * unit(rng));
    b.rj[q] = 1.5e-4 * (0.8 + 0.4 * unit(rng));
    Vec3 n(u(rng), u(rng), u(rng));
    n.normalize();
    const double dist = (b.ri[q] + b.rj[q]) * (1.0 - 0.03 * unit(rng));
    b.dx[q] = dist * n.x();
    b.dy[q] = dist * n.y();
    b.dz[q] = dist * n.z();
    b.mi[q] = 2000.0 * 4.18879 * std::pow(b.ri[q], 3);
    b.mj[q] = 2000.0 * 4.18879 * std::pow(b.rj[q], 3);
    b.dvx[q] = 0.5 * u(rng);
    b.dvy[q] = 0.5 * u(rng);
    b.dvz[q] = 0.5 * u(rng);
    b.wix[q] = 500.0 * u(rng);
    b.wiy[q] = 500.0 * u(rng);
    b.wiz[q] = 500.0 * u(rng);
    b.wjx[q] = 500.0 * u(rng);
    b.wjy[q] = 500.0 * u(rng);
    b.wjz[q] = 500.0 * u(rng);
    b.setProperties(q, pp);
    const double spring = q % 4 == 0 ? 0.0 : 1e-6 * std::pow(10.0, 2.0 * u(rng));  // 1e-8 to 1e-4 m
    b.hx[q] = spring * u(rng);
    b.hy[q] = spring * u(rng);
    b.hz[q] = spring * u(rng);
  }
  return b;
}

ModelSwitches liggghtsSwitches() {
  ModelSwitches law;
  law.tensile_normal_force = false;
  law.tangential_dashpot = false;
  law.coulomb_cap = ModelSwitches::CoulombCap::Spring;
  law.rolling_normal_force = ModelSwitches::RollingNormalForce::Elastic;
  return law;
}

/// Restores the process's path when a test ends.
struct PathGuard {
  SimdPath saved = simdPath();
  ~PathGuard() { setSimdPath(saved); }
};

}  // namespace

TEST(PairBatch, EveryPathGivesTheScalarLawsBits) {
  PathGuard guard;
  struct Law {
    const char* name;
    ModelSwitches switches;
    bool paper;
  };
  ModelSwitches dashpot_spring_cap;
  dashpot_spring_cap.coulomb_cap = ModelSwitches::CoulombCap::Spring;
  const Law laws[] = {{"paper", kPaperLaw, true},
                      {"paper's switches, general code", kPaperLaw, false},
                      {"LIGGGHTS", liggghtsSwitches(), false},
                      {"spring cap with dashpot", dashpot_spring_cap, false}};
  for (const SimdPath path : {SimdPath::Baseline, SimdPath::Avx2, SimdPath::Avx512}) {
    if (!simdPathAvailable(path)) continue;
    setSimdPath(path);
    for (const Law& law : laws) {
      SCOPED_TRACE(std::string(simdPathName(path)) + ", " + law.name);
      std::mt19937_64 rng(7);
      int sliding = 0, sticking = 0, parting = 0, checked = 0;
      for (const std::size_t size : {kPairBatch, std::size_t{1}, std::size_t{3}, std::size_t{37}}) {
        for (int round = 0; round < 20; ++round) {
          PairBatch b = randomBatch(rng, size);
          const PairBatch in = b;
          evaluatePairs(law.switches, law.paper, kDt, b);
          for (std::size_t q = 0; q < size; ++q) {
            const Scalar s = scalarLaw(in, q, law.switches);
            const double got[] = {b.fx[q],  b.fy[q],  b.fz[q], b.tix[q], b.tiy[q], b.tiz[q],      b.tjx[q],
                                  b.tjy[q], b.tjz[q], b.hx[q], b.hy[q],  b.hz[q],  b.capacity[q], b.overlap[q]};
            const double want[] = {s.force.x(),    s.force.y(),    s.force.z(),    s.torque_i.x(), s.torque_i.y(),
                                   s.torque_i.z(), s.torque_j.x(), s.torque_j.y(), s.torque_j.z(), s.history.x(),
                                   s.history.y(),  s.history.z(),  s.capacity,     s.overlap};
            for (std::size_t v = 0; v < std::size(got); ++v)
              ASSERT_TRUE(sameBits(got[v], want[v]))
                  << "slot " << q << " of " << size << ", output " << v << ": " << got[v] << " against " << want[v];
            ++checked;
            const Vec3 h_in(in.hx[q], in.hy[q], in.hz[q]);
            (s.history - h_in).norm() > 0.0 && s.history.norm() < h_in.norm() * 0.999 ? ++sliding : ++sticking;
            const double n_dot_dv = in.dx[q] * in.dvx[q] + in.dy[q] * in.dvy[q] + in.dz[q] * in.dvz[q];
            if (n_dot_dv > 0) ++parting;
          }
        }
      }
      EXPECT_EQ(checked, 20 * (64 + 1 + 3 + 37));
      // The random contacts reach each branch of the law that the selects replace.
      EXPECT_GT(sliding, 100);
      EXPECT_GT(sticking, 100);
      EXPECT_GT(parting, 100);
    }
  }
}

TEST(PairBatch, UnavailablePathsAreRefusedByName) {
  PathGuard guard;
  EXPECT_TRUE(simdPathAvailable(SimdPath::Baseline));
  EXPECT_STREQ(simdPathName(SimdPath::Avx2), "avx2");
  EXPECT_STREQ(simdPathName(SimdPath::Avx512), "avx512");
  for (const SimdPath path : {SimdPath::Avx2, SimdPath::Avx512}) {
    if (simdPathAvailable(path)) continue;
    try {
      setSimdPath(path);
      FAIL() << "set an unavailable path";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(simdPathName(path)), std::string::npos);
    }
  }
}

TEST(PairBatch, ARunIsBitwiseTheSameOnEveryPath) {
  if (!simdPathAvailable(SimdPath::Avx2)) GTEST_SKIP() << "this machine has no AVX2: one path only";
  PathGuard guard;
  for (const auto& model : {kPaperLaw, liggghtsSwitches()}) {
    // The stirred pour at 2 threads (crossing pairs included) on each path: the pair kernel's and
    // the integrator's sweeps both.
    setSimdPath(SimdPath::Baseline);
    const auto a = poreflow::testing::stirredPourState(2, 0.3, model);
    for (const SimdPath path : {SimdPath::Avx2, SimdPath::Avx512}) {
      if (!simdPathAvailable(path)) continue;
      SCOPED_TRACE(simdPathName(path));
      setSimdPath(path);
      const auto b = poreflow::testing::stirredPourState(2, 0.3, model);
      ASSERT_EQ(a.size(), b.size());
      EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
    }
  }
}
