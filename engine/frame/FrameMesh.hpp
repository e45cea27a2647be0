#pragma once
/// @file FrameMesh.hpp
/// The frame's surface as triangles, for ParaView (legacy VTK) and for other codes (ASCII STL,
/// which LIGGGHTS loads as a mesh wall). Each frustum becomes a band of `segments` quads; each
/// node a sphere refined from an octahedron. The triangles overlap where parts meet (a soup,
/// not a closed surface): a viewer and a mesh wall need no more.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/frame/Frame.hpp"

namespace poreflow::engine::frame {

struct TriangleMesh {
  std::vector<Vec3> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

TriangleMesh frameSurface(const Frame& frame, int segments = 8, int sphere_levels = 2);

/// Moves each triangle whose centroid lies beyond [lo_y, hi_y) by -+(hi_y - lo_y), so that it
/// lies in the periodic box as codes that assign elements by their centroid (LIGGGHTS) need.
void wrapPeriodicY(TriangleMesh& mesh, double lo_y, double hi_y);

/// Both throw std::runtime_error naming the file when it cannot be written.
void writeStl(const TriangleMesh& mesh, const std::string& path, const std::string& solid_name = "frame");
void writeVtk(const TriangleMesh& mesh, const std::string& path);

}  // namespace poreflow::engine::frame
