/// @file Integrator.cpp
/// The integrator's sweeps over plain arrays that do not alias, so that they vectorise, compiled
/// for each SimdPath (none brings FMA: the bits are the same on every path).
#include "engine/core/Integrator.hpp"

#include <bit>
#include <cstdint>

#include "engine/core/SimdPath.hpp"

namespace poreflow::engine {

namespace {

[[gnu::always_inline]] inline double drift(
    double* __restrict x, double* __restrict y, double* __restrict z, double* __restrict vx, double* __restrict vy,
    double* __restrict vz, double* __restrict wx, double* __restrict wy, double* __restrict wz,
    const double* __restrict fx, const double* __restrict fy, const double* __restrict fz, const double* __restrict tx,
    const double* __restrict ty, const double* __restrict tz, const double* __restrict im, const double* __restrict ii,
    const double* __restrict rx, const double* __restrict ry, const double* __restrict rz, double gx, double gy,
    double gz, double dt, std::size_t b, std::size_t e) {
  const double half = 0.5 * dt;
  // The largest squared displacement, on its bits: a non-negative double orders as its bits do,
  // and an integer maximum vectorises where a floating-point one does not.
  std::uint64_t largest = 0;
  for (std::size_t i = b; i < e; ++i) {
    vx[i] += (fx[i] * im[i] + gx) * half;
    vy[i] += (fy[i] * im[i] + gy) * half;
    vz[i] += (fz[i] * im[i] + gz) * half;
    wx[i] += tx[i] * ii[i] * half;
    wy[i] += ty[i] * ii[i] * half;
    wz[i] += tz[i] * ii[i] * half;
    x[i] += vx[i] * dt;
    y[i] += vy[i] * dt;
    z[i] += vz[i] * dt;
    const double dx = x[i] - rx[i], dy = y[i] - ry[i], dz = z[i] - rz[i];
    const std::uint64_t d2 = std::bit_cast<std::uint64_t>(dx * dx + dy * dy + dz * dz);
    largest = d2 > largest ? d2 : largest;
  }
  return std::bit_cast<double>(largest);
}

constexpr std::uint64_t kExponent = 0x7ff0000000000000ull;  // all ones: Inf or NaN

// Returns whether some particle's sum of new velocity and spin components is not finite: the
// test is on the sum's bits, which vectorises where std::isfinite would not.
[[gnu::always_inline]] inline bool kick(double* __restrict vx, double* __restrict vy, double* __restrict vz,
                                        double* __restrict wx, double* __restrict wy, double* __restrict wz,
                                        const double* __restrict fx, const double* __restrict fy,
                                        const double* __restrict fz, const double* __restrict tx,
                                        const double* __restrict ty, const double* __restrict tz,
                                        const double* __restrict im, const double* __restrict ii, double gx, double gy,
                                        double gz, double half, std::size_t b, std::size_t e) {
  std::uint64_t nonfinite = 0;
  for (std::size_t i = b; i < e; ++i) {
    const double nvx = vx[i] + (fx[i] * im[i] + gx) * half;
    const double nvy = vy[i] + (fy[i] * im[i] + gy) * half;
    const double nvz = vz[i] + (fz[i] * im[i] + gz) * half;
    const double nwx = wx[i] + tx[i] * ii[i] * half;
    const double nwy = wy[i] + ty[i] * ii[i] * half;
    const double nwz = wz[i] + tz[i] * ii[i] * half;
    vx[i] = nvx;
    vy[i] = nvy;
    vz[i] = nvz;
    wx[i] = nwx;
    wy[i] = nwy;
    wz[i] = nwz;
    const double sum = ((nvx + nvy) + (nvz + nwx)) + (nwy + nwz);
    nonfinite |= (std::bit_cast<std::uint64_t>(sum) & kExponent) == kExponent;
  }
  return nonfinite != 0;
}

// The arguments of drift() and kick() from a store, for each instruction set.
#define POREFLOW_DRIFT_ARGS                                                                                         \
  p.x.data(), p.y.data(), p.z.data(), p.vx.data(), p.vy.data(), p.vz.data(), p.wx.data(), p.wy.data(), p.wz.data(), \
      p.fx.data(), p.fy.data(), p.fz.data(), p.tx.data(), p.ty.data(), p.tz.data(), p.inv_mass.data(),              \
      p.inv_inertia.data(), rx, ry, rz, g.x(), g.y(), g.z(), dt, b, e
#define POREFLOW_KICK_ARGS                                                                                             \
  p.vx.data(), p.vy.data(), p.vz.data(), p.wx.data(), p.wy.data(), p.wz.data(), p.fx.data(), p.fy.data(), p.fz.data(), \
      p.tx.data(), p.ty.data(), p.tz.data(), p.inv_mass.data(), p.inv_inertia.data(), g.x(), g.y(), g.z(), half, b, e

double driftBaseline(ParticleStore& p, const double* rx, const double* ry, const double* rz, const Vec3& g, double dt,
                     std::size_t b, std::size_t e) {
  return drift(POREFLOW_DRIFT_ARGS);
}
__attribute__((target("avx2"))) double driftAvx2(ParticleStore& p, const double* rx, const double* ry, const double* rz,
                                                 const Vec3& g, double dt, std::size_t b, std::size_t e) {
  return drift(POREFLOW_DRIFT_ARGS);
}
__attribute__((target("avx512f"))) double driftAvx512(ParticleStore& p, const double* rx, const double* ry,
                                                      const double* rz, const Vec3& g, double dt, std::size_t b,
                                                      std::size_t e) {
  return drift(POREFLOW_DRIFT_ARGS);
}

bool kickBaseline(ParticleStore& p, const Vec3& g, double half, std::size_t b, std::size_t e) {
  return kick(POREFLOW_KICK_ARGS);
}
__attribute__((target("avx2"))) bool kickAvx2(ParticleStore& p, const Vec3& g, double half, std::size_t b,
                                              std::size_t e) {
  return kick(POREFLOW_KICK_ARGS);
}
__attribute__((target("avx512f"))) bool kickAvx512(ParticleStore& p, const Vec3& g, double half, std::size_t b,
                                                   std::size_t e) {
  return kick(POREFLOW_KICK_ARGS);
}

#undef POREFLOW_DRIFT_ARGS
#undef POREFLOW_KICK_ARGS

}  // namespace

double driftRange(ParticleStore& p, const double* rx, const double* ry, const double* rz, const Vec3& gravity_m_per_s2,
                  double dt_s, std::size_t b, std::size_t e) {
  switch (simdPath()) {
    case SimdPath::Avx512:
      return driftAvx512(p, rx, ry, rz, gravity_m_per_s2, dt_s, b, e);
    case SimdPath::Avx2:
      return driftAvx2(p, rx, ry, rz, gravity_m_per_s2, dt_s, b, e);
    default:
      return driftBaseline(p, rx, ry, rz, gravity_m_per_s2, dt_s, b, e);
  }
}

std::size_t kickRange(ParticleStore& p, const Vec3& gravity_m_per_s2, double half_dt_s, std::size_t b, std::size_t e) {
  bool nonfinite = false;
  switch (simdPath()) {
    case SimdPath::Avx512:
      nonfinite = kickAvx512(p, gravity_m_per_s2, half_dt_s, b, e);
      break;
    case SimdPath::Avx2:
      nonfinite = kickAvx2(p, gravity_m_per_s2, half_dt_s, b, e);
      break;
    default:
      nonfinite = kickBaseline(p, gravity_m_per_s2, half_dt_s, b, e);
  }
  if (!nonfinite) return e;
  for (std::size_t i = b; i < e; ++i) {  // rare: find the first
    const double sum = ((p.vx[i] + p.vy[i]) + (p.vz[i] + p.wx[i])) + (p.wy[i] + p.wz[i]);
    if ((std::bit_cast<std::uint64_t>(sum) & kExponent) == kExponent) return i;
  }
  return e;
}

}  // namespace poreflow::engine
