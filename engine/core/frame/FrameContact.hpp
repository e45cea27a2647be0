#pragma once
/// @file FrameContact.hpp
/// Where a sphere touches a part of the frame (Frame.hpp): a strut's lateral surface or a node
/// sphere. Pure geometry; the force is the engine's usual contact law (ForceLoop.cpp).
#include <cmath>
#include <optional>

#include "engine/core/frame/Frame.hpp"

namespace poreflow::engine::frame {

struct FrameTouch {
  double overlap_m;  ///< > 0
  Vec3 normal;       ///< unit, from the frame surface towards the sphere's centre
  /// Hertz radius of the contact. Sphere (radius r) on a node (radius r_n): r r_n / (r + r_n).
  /// Sphere on a strut: the strut's surface is curved around its axis only (radius of
  /// curvature rho / cos(alpha) for local radius rho and taper angle alpha; a frustum's
  /// generator is straight), so the relative curvatures are 1/r + cos(alpha)/rho across and 1/r
  /// along, and Hertz's equivalent radius is their geometric mean, sqrt(R_across R_along), the
  /// usual form for elliptical contacts (the ellipticity correction of the force stays within a
  /// few percent for the ratios here, r / rho ~ 1-3).
  double reduced_radius_m;
};

/// The sphere (centre c, radius r) against strut s: the nearest point of its lateral surface,
/// found in the plane through c and the axis, where the surface is two straight segments (ends
/// to middle). Only points strictly between the strut's end planes count: beyond them the node
/// sphere at the vertex is the surface.
std::optional<FrameTouch> touchStrut(const Strut& s, const Vec3& c, double r);
/// The same strut closed by flat discs (radius r_end) in its end planes, for a frame without
/// node spheres (ModelSwitches::frame_nodes false), where nothing else closes the ends. Beyond
/// an end plane the nearest point is on the disc's face or its rim; a centre inside the strut
/// nearer an end plane than the lateral surface is pushed out through that end. The cap's Hertz
/// radius is the sphere's, as on a triangle mesh's facets and edges.
std::optional<FrameTouch> touchClosedStrut(const Strut& s, const Vec3& c, double r);
std::optional<FrameTouch> touchNode(const FrameNode& n, const Vec3& c, double r);
/// The sphere against an orifice plate: a face (Hertz radius r) away from the hole, the rim's
/// torus near it. On the rim the surface is convex across the tube (radius t/2) and concave
/// along the rim (radius ~ D_o/2 + t/2 around the axis): R_across = (1/r + 2/t)^-1,
/// R_along = (1/r - 1/R_rim)^-1 (capped at 100 r where the rim is as curved as the sphere),
/// and the Hertz radius their geometric mean, as for struts.
std::optional<FrameTouch> touchPlate(const OrificePlate& plate, const Vec3& c, double r);

/// Whether a sphere centred at height z reaches into the plate's slab from up to `reach` away
/// (its radius: it touches; its radius and half a skin: it may before the next rebuild).
inline bool reachesPlateSlab(const OrificePlate& plate, double z, double reach) {
  const double half_t = 0.5 * plate.thickness_m;
  return std::abs(z - (plate.centre_m.z() - half_t)) < half_t + reach;
}

class FrameGrid;

/// Whether a sphere (centre c, radius r) overlaps any part of `frame` (struts, nodes, plates).
/// `grid` must be built over `frame` with a margin of at least r.
bool sphereOverlapsFrame(const Frame& frame, const FrameGrid& grid, const Vec3& c, double r);

}  // namespace poreflow::engine::frame
