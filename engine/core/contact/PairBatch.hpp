#pragma once
/// @file PairBatch.hpp
/// The contact law of ContactLaw.hpp for a batch of touching particle pairs at once, in
/// structure-of-arrays form, so that the compiler runs several contacts per instruction.
///
/// One contact's law is a dependent chain of square roots and divisions (the distance, sqrt(R
/// delta), sqrt(k_n m*), the Coulomb caps); one contact at a time, the core waits on that chain.
/// Here each stage runs over the whole batch, its branches as selects, and the loop is compiled
/// three times: for any x86-64 (SSE2, two contacts per instruction), AVX2 (four) and AVX-512
/// (eight), as SimdPath.hpp chooses. All compute exactly the
/// operations of evaluateContact in the same order (a select of 1.0 where a branch would not
/// scale), so every path gives the same bits as the scalar law: docs/engine.md, "The pair kernel and the vectorised
/// sweeps"; tests/unit/test_pair_batch.cpp.
#include <cstddef>

#include "engine/core/Material.hpp"
#include "engine/core/contact/ModelSwitches.hpp"

namespace poreflow::engine::contact {

/// Contacts per batch: its arrays (about 14 KiB) stay in the first-level cache.
inline constexpr std::size_t kPairBatch = 64;

/// Up to kPairBatch touching pairs (i, j). The gather fills the inputs, evaluatePairs the outputs.
struct alignas(64) PairBatch {
  std::size_t size = 0;
  // In: geometry and kinematics.
  double dx[kPairBatch], dy[kPairBatch], dz[kPairBatch];     ///< x_i - x_j (minimum image) [m]
  double ri[kPairBatch], rj[kPairBatch];                     ///< radii [m]
  double mi[kPairBatch], mj[kPairBatch];                     ///< masses [kg]
  double dvx[kPairBatch], dvy[kPairBatch], dvz[kPairBatch];  ///< v_i - v_j [m/s]
  double wix[kPairBatch], wiy[kPairBatch], wiz[kPairBatch];  ///< omega_i [rad/s]
  double wjx[kPairBatch], wjy[kPairBatch], wjz[kPairBatch];  ///< omega_j [rad/s]
  // In: the pair's material (PairProperties).
  double e_star[kPairBatch], g_star[kPairBatch], beta[kPairBatch];
  double mu_s[kPairBatch], mu_r[kPairBatch], eta_t_factor[kPairBatch];
  // In and out: the tangential spring delta_T [m].
  double hx[kPairBatch], hy[kPairBatch], hz[kPairBatch];
  // Out: force on i (j gets minus it), tangential torques, rolling capacity mu_r |F| R, overlap.
  double fx[kPairBatch], fy[kPairBatch], fz[kPairBatch];
  double tix[kPairBatch], tiy[kPairBatch], tiz[kPairBatch];
  double tjx[kPairBatch], tjy[kPairBatch], tjz[kPairBatch];
  double capacity[kPairBatch], overlap[kPairBatch];

  /// Slot q's material.
  void setProperties(std::size_t q, const PairProperties& pp) {
    e_star[q] = pp.effective_modulus_Pa;
    g_star[q] = pp.effective_shear_Pa;
    beta[q] = pp.damping_ratio;
    mu_s[q] = pp.sliding_friction;
    mu_r[q] = pp.rolling_friction;
    eta_t_factor[q] = pp.tangential_damping_factor;
  }
};

/// Every contact of `batch` through the law `law` (evaluateContact's, bit for bit), its history
/// advanced by one step of dt_s, on the process's SimdPath. `paper` says that `law` is kPaperLaw, whose switch tests
/// the compiler then folds away.
void evaluatePairs(const ModelSwitches& law, bool paper, double dt_s, PairBatch& batch);

}  // namespace poreflow::engine::contact
