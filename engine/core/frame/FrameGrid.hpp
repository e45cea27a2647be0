#pragma once
/// @file FrameGrid.hpp
/// A static grid over the frame, built once: each cell lists the struts and nodes whose
/// bounding boxes (radius and margin included) meet it, so that a point or a sphere finds the
/// few frame parts near it without looking at the others. Points beyond every box (above the
/// frame, say) fall in an empty cell and find nothing.
#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/frame/Frame.hpp"

namespace poreflow::engine::frame {

class FrameGrid {
 public:
  /// @param cell_m edge of a grid cell [m]; parts are listed in every cell their box meets.
  /// @param margin_m the boxes are grown by this much: with the largest particle radius, the
  ///        cell of a sphere's centre lists every part the sphere can touch.
  /// The grid refers to `frame`, which must outlive it.
  FrameGrid(const Frame& frame, double cell_m, double margin_m = 0.0);

  std::span<const std::uint32_t> strutsNear(const Vec3& p) const { return range(m_strut_start, m_struts, cellOf(p)); }
  std::span<const std::uint32_t> nodesNear(const Vec3& p) const { return range(m_node_start, m_nodes, cellOf(p)); }

  /// Whether p lies inside the frame (any strut or node).
  bool inside(const Vec3& p) const;
  /// Appends to `out` the parts whose surface may lie within `reach` of c (reach <= margin):
  /// struts as their index k, nodes as struts.size() + k, struts first, each in the grid's order;
  /// c's cell's candidates, kept if the distance to the strut's axis less its largest radius (to
  /// the node's centre less its radius) is below reach.
  void partsWithin(const Vec3& c, double reach, std::vector<std::uint32_t>& out) const;

 private:
  std::size_t cellOf(const Vec3& p) const;
  static std::span<const std::uint32_t> range(const std::vector<std::uint32_t>& start,
                                              const std::vector<std::uint32_t>& items, std::size_t c) {
    return {items.data() + start[c], items.data() + start[c + 1]};
  }

  const Frame& m_frame;
  Vec3 m_lo;
  double m_inv_cell;
  int m_n[3];
  std::size_t m_empty_cell = 0;                        ///< the index of the empty range, for points outside the grid
  std::vector<std::uint32_t> m_strut_start, m_struts;  ///< CSR by cell
  std::vector<std::uint32_t> m_node_start, m_nodes;
};

}  // namespace poreflow::engine::frame
