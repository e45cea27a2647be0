/// @file PairBatch.cpp
/// The batch law and its choice of instruction set. The body below is evaluateContact's
/// (ContactLaw.hpp, NormalHertz.hpp, TangentialMindlin.hpp) operation for operation, with
/// Eigen's evaluation order spelt out: a dot product is (x + y) + z, a cross product Eigen's
/// formula, a scalar times a vector each component's product.
#include "engine/core/contact/PairBatch.hpp"

#include <cmath>

#include "engine/core/SimdPath.hpp"
#include "engine/core/contact/NormalHertz.hpp"

namespace poreflow::engine::contact {

namespace {

template <bool kPaper>
[[gnu::always_inline]] inline void pairLaws(const ModelSwitches& configured, double dt, PairBatch& b) {
  const ModelSwitches& sw = lawOf<kPaper>(configured);
  const bool tensile = sw.tensile_normal_force, dashpot = sw.tangential_dashpot;
  const bool cap_total = sw.coulomb_cap == ModelSwitches::CoulombCap::Total;
  const bool rolling_total = sw.rolling_normal_force == ModelSwitches::RollingNormalForce::Total;
  const std::size_t count = b.size;
  for (std::size_t q = 0; q < count; ++q) {
    // Geometry (Simulation's pair gather and pairLaw).
    const double ri = b.ri[q], rj = b.rj[q], sum_r = ri + rj;
    const double d2 = (b.dx[q] * b.dx[q] + b.dy[q] * b.dy[q]) + b.dz[q] * b.dz[q];
    const double dist = std::sqrt(d2);
    const double overlap = sum_r - dist;
    const double inv_dist = 1.0 / dist;
    const double nx = b.dx[q] * inv_dist, ny = b.dy[q] * inv_dist, nz = b.dz[q] * inv_dist;
    const double reduced_radius = ri * rj / sum_r;
    const double effective_mass = b.mi[q] * b.mj[q] / (b.mi[q] + b.mj[q]);
    const double lever_i = ri - 0.5 * overlap, lever_j = rj - 0.5 * overlap;
    // Relative velocity at the contact point, its normal and tangential parts.
    const double ax = lever_i * b.wix[q] + lever_j * b.wjx[q];
    const double ay = lever_i * b.wiy[q] + lever_j * b.wjy[q];
    const double az = lever_i * b.wiz[q] + lever_j * b.wjz[q];
    const double vx = b.dvx[q] - (ay * nz - az * ny);
    const double vy = b.dvy[q] - (az * nx - ax * nz);
    const double vz = b.dvz[q] - (ax * ny - ay * nx);
    const double vn = (vx * nx + vy * ny) + vz * nz;
    const double vtx = vx - vn * nx, vty = vy - vn * ny, vtz = vz - vn * nz;
    // hertzNormal.
    const double sqrt_rd = std::sqrt(reduced_radius * overlap);
    const double k_n = 2.0 * b.e_star[q] * sqrt_rd;
    const double elastic = (2.0 / 3.0) * k_n * overlap;
    const double eta_n = -kDampingPrefactor * b.beta[q] * std::sqrt(k_n * effective_mass);
    const double damped = elastic + eta_n * vn;
    const double total = !tensile && damped < 0.0 ? 0.0 : damped;
    const double fn_abs = std::abs(total);
    const double eta_t = dashpot ? eta_n * b.eta_t_factor[q] : 0.0;
    // mindlinTangential: the spring onto the tangent plane, advanced, capped.
    const double limit = b.mu_s[q] * fn_abs;
    const double hn = (b.hx[q] * nx + b.hy[q] * ny) + b.hz[q] * nz;
    double hx = b.hx[q] - hn * nx, hy = b.hy[q] - hn * ny, hz = b.hz[q] - hn * nz;
    hx = hx + vtx * dt;
    hy = hy + vty * dt;
    hz = hz + vtz * dt;
    const double k_t = 8.0 * b.g_star[q] * sqrt_rd;
    const double cap2 = limit * limit;
    double sx = -k_t * hx, sy = -k_t * hy, sz = -k_t * hz;
    const double s2 = (sx * sx + sy * sy) + sz * sz;
    const bool sliding = s2 > cap2;
    // Both sides of each cap are computed and one is selected (x 1.0 is exact): a branch would
    // stop the loop from being vectorised.
    const double slide_scale = limit / std::sqrt(s2);
    const double slide = sliding ? slide_scale : 1.0;
    hx *= slide;
    hy *= slide;
    hz *= slide;
    sx *= slide;
    sy *= slide;
    sz *= slide;
    const bool spring_only = !cap_total && sliding;
    double ftx = sx + eta_t * vtx, fty = sy + eta_t * vty, ftz = sz + eta_t * vtz;
    const double f2 = (ftx * ftx + fty * fty) + ftz * ftz;
    const double cap_scale = limit / std::sqrt(f2);
    const double cap = cap_total && f2 > cap2 ? cap_scale : 1.0;
    ftx = spring_only ? sx : ftx * cap;
    fty = spring_only ? sy : fty * cap;
    ftz = spring_only ? sz : ftz * cap;
    b.hx[q] = hx;
    b.hy[q] = hy;
    b.hz[q] = hz;
    // The result (evaluateContact) and the rolling capacity.
    const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
    b.fx[q] = total * nx + ftx;
    b.fy[q] = total * ny + fty;
    b.fz[q] = total * nz + ftz;
    b.tix[q] = -lever_i * cx;
    b.tiy[q] = -lever_i * cy;
    b.tiz[q] = -lever_i * cz;
    b.tjx[q] = -lever_j * cx;
    b.tjy[q] = -lever_j * cy;
    b.tjz[q] = -lever_j * cz;
    const double rolling_force = rolling_total ? fn_abs : std::abs(elastic);
    b.capacity[q] = b.mu_r[q] * rolling_force * reduced_radius;
    b.overlap[q] = overlap;
  }
}

// The same body compiled for each instruction set. Neither "avx2" nor "avx512f" brings FMA, so no
// product and sum are fused into one rounding: the bits stay the scalar law's.
void lawsBaseline(const ModelSwitches& law, bool paper, double dt, PairBatch& b) {
  if (paper) pairLaws<true>(law, dt, b);
  else pairLaws<false>(law, dt, b);
}

__attribute__((target("avx2"))) void lawsAvx2(const ModelSwitches& law, bool paper, double dt, PairBatch& b) {
  if (paper) pairLaws<true>(law, dt, b);
  else pairLaws<false>(law, dt, b);
}

__attribute__((target("avx512f"))) void lawsAvx512(const ModelSwitches& law, bool paper, double dt, PairBatch& b) {
  if (paper) pairLaws<true>(law, dt, b);
  else pairLaws<false>(law, dt, b);
}

}  // namespace

void evaluatePairs(const ModelSwitches& law, bool paper, double dt_s, PairBatch& batch) {
  switch (simdPath()) {
    case SimdPath::Avx512:
      lawsAvx512(law, paper, dt_s, batch);
      break;
    case SimdPath::Avx2:
      lawsAvx2(law, paper, dt_s, batch);
      break;
    default:
      lawsBaseline(law, paper, dt_s, batch);
  }
}

}  // namespace poreflow::engine::contact
