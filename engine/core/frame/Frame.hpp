#pragma once
/// @file Frame.hpp
/// The porous frame of the paper's Appendix A: struts along the edges of a Voronoi tessellation
/// of jittered lattice seeds, round in section and thinner in the middle than at the ends,
/// joined by spheres at the Voronoi vertices. Built by buildVoronoiFrame (VoronoiFrame.hpp).
///
/// A strut's radius falls linearly from r_end at both ends to r_mid at the middle, so each
/// strut is two truncated cones (frusta): a sphere's nearest point on such a surface lies in
/// the plane through the sphere's centre and the axis, where the surface is a straight segment,
/// which keeps distance and contact exact and cheap. A node sphere of radius r_end at every
/// Voronoi vertex fills the joint where three or more struts meet, so no seam is left open.
#include <cstddef>
#include <vector>

#include "engine/core/Types.hpp"

namespace poreflow::engine::frame {

/// The paper's S_min / S_max ~ 0.6: the middle's cross-section over the ends' (an area ratio;
/// r_mid / r_end is its square root).
inline constexpr double kPaperMidToEndAreaRatio = 0.6;

struct Strut {
  Vec3 a_m, b_m;        ///< centreline end points [m]
  double end_radius_m;  ///< radius at both ends, r_end [m]
  double mid_radius_m;  ///< radius at the middle, r_mid [m]

  double length_m() const { return (b_m - a_m).norm(); }
  /// Radius at axial distance t from a, 0 <= t <= length [m].
  double radiusAt(double t_m, double length_m) const {
    const double half = 0.5 * length_m;
    const double from_middle = t_m < half ? half - t_m : t_m - half;  // 0 .. half
    return mid_radius_m + (end_radius_m - mid_radius_m) * (half > 0.0 ? from_middle / half : 1.0);
  }
  /// Volume of the two frusta, pi L (r_e^2 + r_e r_m + r_m^2) / 3 [m^3].
  double volume_m3() const;
};

/// A sphere at a Voronoi vertex, where struts meet.
struct FrameNode {
  Vec3 centre_m;
  double radius_m;
};

/// A flat horizontal plate with one circular hole, for the paper's single-bottleneck case: faces
/// at z_top and z_top - t, and a rim rounded as a half torus (tube radius t/2), so the hole is
/// D_o wide at mid-thickness and every point of the surface has a tangent plane.
struct OrificePlate {
  Vec3 centre_m;           ///< hole axis at the top face: (x, y, z_top)
  double hole_diameter_m;  ///< D_o, at mid-thickness
  double thickness_m;      ///< t > 0
};

/// How far from a y face a part of a periodic frame gets an image beyond the other face [m]:
/// more than any particle radius plus half a skin that poreflow runs with (dp <= 1.5 mm).
inline constexpr double kPeriodicImageReach_m = 1e-3;

struct Frame {
  Vec3 lo_m = Vec3::Zero(), hi_m = Vec3::Zero();  ///< the box the frame fills
  bool periodic_y = false;
  /// struts[0, frame_struts) and nodes[0, frame_nodes) are the frame; the rest are images of
  /// parts near the y faces of a periodic frame, shifted by -+Ly, for contact and sampling.
  /// Frames built by hand leave these at their default: all parts are the frame.
  std::size_t frame_struts = ~std::size_t{0}, frame_nodes = ~std::size_t{0};
  std::size_t strutCount() const { return std::min(frame_struts, struts.size()); }
  std::size_t nodeCount() const { return std::min(frame_nodes, nodes.size()); }
  std::vector<Vec3> seeds_m;            ///< Voronoi seeds: one cell each
  std::vector<double> cell_volumes_m3;  ///< volume of each seed's cell, clipped to the box
  std::vector<Strut> struts;            ///< Voronoi edges clipped to the box
  std::vector<FrameNode> nodes;         ///< Voronoi vertices inside the box
  std::vector<OrificePlate> plates;     ///< orifice plates (with or instead of struts)

  double boxVolume_m3() const {
    const Vec3 d = hi_m - lo_m;
    return d.x() * d.y() * d.z();
  }
  double totalStrutLength_m() const;
  /// Sum of the struts' frusta volumes, overlaps and nodes not counted [m^3].
  double strutVolume_m3() const;
};

/// Radii (r_end, r_mid) that give a mean cross-section `mean_section_m2` along the strut with
/// r_mid / r_end = sqrt(area_ratio): the mean area of a linearly tapered strut is
/// pi (r_e^2 + r_e r_m + r_m^2) / 3.
struct StrutRadii {
  double end_m, mid_m;
};
StrutRadii strutRadiiForMeanSection(double mean_section_m2, double area_ratio);

/// Whether point p lies inside strut s (between its end planes, within its local radius).
bool insideStrut(const Strut& s, const Vec3& p);
inline bool insideNode(const FrameNode& n, const Vec3& p) {
  return (p - n.centre_m).squaredNorm() < n.radius_m * n.radius_m;
}

}  // namespace poreflow::engine::frame
