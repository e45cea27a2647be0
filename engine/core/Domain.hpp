#pragma once
/// @file Domain.hpp
/// The simulation box, its per-axis boundaries, and plane walls.
#include <array>
#include <string>
#include <vector>

#include "engine/core/Types.hpp"

namespace poreflow::engine {

/// What happens at the two faces of the box along one axis.
enum class Boundary {
  Walls,     ///< a plane wall at lo and at hi, of the box's wall material
  Periodic,  ///< particles leaving at hi re-enter at lo; contacts act across the faces
  Open,      ///< nothing: particles may leave (the neighbour grid clamps them to its edge)
};

const char* boundaryName(Boundary b);

/// Minimum image of a coordinate difference d along a periodic axis of length len, for
/// |d| < 1.5 len (positions are kept wrapped into the box, so differences are below len).
inline double minimumImage(double d, double len) {
  if (d > 0.5 * len) return d - len;
  if (d < -0.5 * len) return d + len;
  return d;
}

/// An infinite plane. Particles interact with the half-space behind it: a sphere of radius r at
/// x overlaps by r - (x - point).normal when that is positive.
struct Wall {
  std::string name;
  Vec3 point_m = Vec3::Zero();           ///< a point on the plane [m]
  Vec3 normal = Vec3::UnitZ();           ///< unit normal, pointing into the domain
  Vec3 velocity_m_per_s = Vec3::Zero();  ///< prescribed velocity (the moving plate) [m/s]
  MaterialIndex material = 0;
};

/// Axis-aligned box [lo, hi) with a boundary kind per axis. The neighbour grid spans it.
struct Box {
  Vec3 lo_m = Vec3::Zero();
  Vec3 hi_m = Vec3::Ones();
  std::array<Boundary, 3> boundary{Boundary::Walls, Boundary::Walls, Boundary::Walls};
  MaterialIndex wall_material = 0;  ///< material of the walls that Boundary::Walls creates

  double length(int axis) const { return hi_m[axis] - lo_m[axis]; }
  bool periodic(int axis) const { return boundary[static_cast<std::size_t>(axis)] == Boundary::Periodic; }

  /// Throws InputError when lo >= hi on an axis or a coordinate is not finite.
  void validate() const;

  /// The plane walls that Boundary::Walls axes stand for, normals pointing inwards.
  std::vector<Wall> boundaryWalls() const;
};

}  // namespace poreflow::engine
