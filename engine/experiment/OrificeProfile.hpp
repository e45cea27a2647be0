#pragma once
/// @file OrificeProfile.hpp
/// The velocity and packing-fraction profiles across an orifice's outlet plane, from the exits
/// alone. The crossings of a disc or annulus of area A over a time T give its number flux
/// j = N / (A T); the time-averaged number density in the plane is j <1/v_z> over the crossings
/// (each sphere crosses at v_z and so is counted with weight 1/v_z per unit time), so
/// phi = V_p sum(1/v_z) / (A T) and the density-weighted mean speed is N / sum(1/v_z). These are
/// the profiles whose self-similarity underlies Beverloo's law: v0 ~ sqrt(g D_o) at the centre,
/// phi saturating with D_o (Janda, Zuriguel and Maza, PRL 108, 248001, 2012).
#include <cstddef>
#include <optional>
#include <vector>

namespace poreflow::engine::experiment {

struct OrificeBin {
  double r_lo_over_R = 0.0, r_hi_over_R = 0.0;  ///< the annulus, in units of the hole's radius
  std::size_t exits = 0;                        ///< exits in it (all, downward or not)
  std::optional<double> v_z_m_per_s;            ///< density-weighted mean speed (downward exits)
  double phi = 0.0;                             ///< time-averaged packing fraction in the plane
};

struct OrificeProfileResult {
  std::vector<OrificeBin> bins;        ///< from the axis out
  std::size_t exits_not_downward = 0;  ///< crossings whose speed was not downward at the step's end
};

/// Profiles over `bins` annuli of equal width out to R_o from exits at times >= t_from_s in a
/// window of `duration_s` after t_from_s. The lists are per exit; V_p the sphere's volume. A
/// crossing whose v_z is not downward (a sphere pushed back up) has no finite 1/v_z: it counts in
/// `exits` and `exits_not_downward` but not in v_z or phi.
OrificeProfileResult orificeProfile(const std::vector<double>& exit_times_s, const std::vector<double>& exit_vz_m_per_s,
                                    const std::vector<double>& exit_r_m, double t_from_s, double duration_s,
                                    double R_o_m, double V_p_m3, int bins);

}  // namespace poreflow::engine::experiment
