#pragma once
/// @file ModelSwitches.hpp
/// The contact law's documented switches (no Eigen here: job specs carry them).
#include <cstdint>

namespace poreflow::engine::contact {

/// Documented model switches (docs/engine.md "Model switches"). The defaults are the paper's
/// law; the other settings are LIGGGHTS 3.8's choices, so that a user can see what each moves.
struct ModelSwitches {
  /// Whether F_N = F_NE + F_ND may become negative (tensile) near the end of a contact. Default
  /// true: the formula as it stands, as in LIGGGHTS; the realised restitution then matches e.
  bool tensile_normal_force = true;
  /// Whether the tangential dashpot eta_T acts (default true, as in the paper).
  bool tangential_dashpot = true;
  /// What the Coulomb cap mu_s |F_N| bounds. Total: spring plus dashpot (Eq. B2c's min[]).
  /// Spring (LIGGGHTS): only the spring is tested; a sliding contact's force is the capped
  /// spring with no dashpot, a sticking one's spring plus dashpot, which may exceed the cap.
  enum class CoulombCap : std::uint8_t { Total, Spring };
  CoulombCap coulomb_cap = CoulombCap::Total;
  /// The normal force in the rolling torque mu_r |F| R: Total |F_NE + F_ND| (Eq. B2d), or
  /// Elastic F_NE alone (LIGGGHTS's cdt uses k_n delta).
  enum class RollingNormalForce : std::uint8_t { Total, Elastic };
  RollingNormalForce rolling_normal_force = RollingNormalForce::Total;
  /// Whether |M_R| is capped at the torque that stops the relative rotation within a step
  /// (RollingCdt.hpp). false (LIGGGHTS): the full torque whenever the spin is not zero, which
  /// chatters about rest.
  bool rolling_guard = true;
  /// Whether M_R opposes the whole relative spin, twisting about the normal included (the
  /// paper's xi_R), or (false, LIGGGHTS) only its part in the tangent plane.
  bool rolling_resists_twist = true;
  /// The Hertz radius of a sphere's touch on the frame: the touch's own curvature (a strut's
  /// cross-section, a node's sphere), or the sphere's radius, as on a flat facet (LIGGGHTS's
  /// triangle mesh).
  enum class FrameContactRadius : std::uint8_t { Curvature, Sphere };
  FrameContactRadius frame_contact_radius = FrameContactRadius::Curvature;
  /// Whether the node spheres at the struts' joints are contact surfaces (false: the struts
  /// alone).
  bool frame_nodes = true;

  bool operator==(const ModelSwitches&) const = default;
};

/// The paper's law, as a constant the force loop's paper-law instantiation reads: its switch
/// tests then fold away at compile time.
inline constexpr ModelSwitches kPaperLaw{};

/// The law a loop compiled for `kPaper` runs: the constant, or the simulation's switches.
template <bool kPaper>
constexpr const ModelSwitches& lawOf(const ModelSwitches& configured) {
  if constexpr (kPaper) return kPaperLaw;
  else return configured;
}

}  // namespace poreflow::engine::contact
