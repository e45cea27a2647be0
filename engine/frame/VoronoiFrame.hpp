#pragma once
/// @file VoronoiFrame.hpp
/// Builds the paper's frame (Appendix A) with CGAL: seeds on a jittered lattice, their Voronoi
/// diagram as the dual of the 3-D Delaunay triangulation, struts along its edges.
#include <cstdint>

#include "engine/core/frame/Frame.hpp"

namespace poreflow::engine::frame {

/// What defines a frame. Lengths in metres.
/// The most cells (seeds) a frame may have: 100 x 50 x 10 mm at 1 mm spacing, ten times the
/// paper's largest (18 x 9 x 20 mm).
inline constexpr std::size_t kMaxFrameCells = 50000;

struct FrameSpec {
  Vec3 box_m{6e-3, 3e-3, 20e-3};  ///< Lx, Ly, Lz; the box is [0, L] on each axis
  /// Lattice spacings: b along x, c along y, a along z (the paper's names), each in
  /// [1, 1.5] mm. The number of seeds along an axis is round(L / spacing) and the lattice is
  /// stretched to fit the box exactly, so the spacing realised may differ slightly.
  double spacing_x_m = 1e-3, spacing_y_m = 1e-3, spacing_z_m = 1e-3;
  /// Mean strut cross-section S (paper: 0.0104 mm^2).
  double mean_section_m2 = 0.0104e-6;
  /// S_min / S_max, the middle's area over the ends' (paper: ~0.6); 1 gives straight struts.
  double mid_to_end_area_ratio = kPaperMidToEndAreaRatio;
  std::uint64_t seed = 1;  ///< the seeds' jitter; the same seed, the same frame
  /// Periodic in y (for the DEM box, which is): the cells continue across the y faces, which
  /// then carry no struts of their own, and struts that cross them continue on the other side.
  bool periodic_y = false;

  /// Throws InputError naming what is wrong: a box under three cells on an axis, a spacing
  /// outside [1, 1.5] mm, more than kMaxFrameCells cells, a strut as thick as a cell, a ratio
  /// outside (0, 1].
  void validate() const;
};

/// The realised lattice: seeds per axis and their spacing.
struct Lattice {
  int cells[3];
  double spacing_m[3];
};
Lattice latticeOf(const FrameSpec& spec);

/// Seeds, then the Voronoi diagram of CGAL's Delaunay triangulation.
///
/// Seeds: lattice point P at the centre of each lattice cell, moved to P + R_m (2R - 1) on each
/// axis independently with R uniform in [0, 1) (the paper's Eq. A1, a cube of half-width R_m),
/// R_m = min(a, b, c) / 3.
///
/// Cells: each seed's Voronoi cell clipped to the box (the box cut by the bisector planes with
/// its Delaunay neighbours), a closed convex polyhedron. Struts: every edge of every cell, each
/// once. That includes the edges the box faces cut: on each face the cells' sections form a
/// mesh of struts, as in the paper ("edges ... modified to align with the shape of the
/// boundary"), and the box's own edges. Without them the default frame's V_F would fall far
/// short of the paper's ~22.7 mm^3 (docs/engine.md, "Struts"). Each strut tapers over its own
/// length. Nodes: a sphere of radius r_end at every cell vertex.
///
/// Periodic in y: the seeds' images at y -+ Ly take part in the triangulation (CGAL's periodic
/// triangulation is periodic on all three axes, this frame on one), the cells are cut by the
/// box in x and z only, and each edge is kept once, where its midpoint lies in [0, Ly).
Frame buildVoronoiFrame(const FrameSpec& spec);

}  // namespace poreflow::engine::frame
