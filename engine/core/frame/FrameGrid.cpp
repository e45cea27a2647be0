#include "engine/core/frame/FrameGrid.hpp"

#include <algorithm>
#include <cmath>

namespace poreflow::engine::frame {

namespace {

/// Distance from p to the segment ab.
double segmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

/// Lists item k in every cell of the box [lo, hi] (clamped to the grid) for which keep(k, cell
/// centre) holds, as CSR.
template <class BoxOf, class Keep>
void fill(std::size_t count, BoxOf boxOf, Keep keep, const Vec3& grid_lo, double inv_cell, const int n[3],
          std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& items) {
  const std::size_t cells = static_cast<std::size_t>(n[0]) * n[1] * n[2];
  std::vector<std::vector<std::uint32_t>> per(cells);
  for (std::size_t k = 0; k < count; ++k) {
    Vec3 lo, hi;
    boxOf(k, lo, hi);
    int c0[3], c1[3];
    for (int a = 0; a < 3; ++a) {
      c0[a] = std::clamp(static_cast<int>(std::floor((lo[a] - grid_lo[a]) * inv_cell)), 0, n[a] - 1);
      c1[a] = std::clamp(static_cast<int>(std::floor((hi[a] - grid_lo[a]) * inv_cell)), 0, n[a] - 1);
    }
    for (int z = c0[2]; z <= c1[2]; ++z)
      for (int y = c0[1]; y <= c1[1]; ++y)
        for (int x = c0[0]; x <= c1[0]; ++x) {
          const Vec3 centre = grid_lo + (Vec3(x, y, z) + Vec3::Constant(0.5)) / inv_cell;
          if (keep(k, centre))
            per[(static_cast<std::size_t>(z) * n[1] + y) * n[0] + x].push_back(static_cast<std::uint32_t>(k));
        }
  }
  // One more, empty, range: the cell of every point outside the grid.
  start.assign(cells + 2, 0);
  for (std::size_t c = 0; c < cells; ++c) start[c + 1] = start[c] + static_cast<std::uint32_t>(per[c].size());
  start[cells + 1] = start[cells];
  items.clear();
  items.reserve(start[cells]);
  for (const auto& v : per) items.insert(items.end(), v.begin(), v.end());
}

}  // namespace

FrameGrid::FrameGrid(const Frame& frame, double cell_m, double margin_m) : m_frame(frame) {
  m_inv_cell = 1.0 / cell_m;
  // The grid spans the parts' boxes grown by the margin (images beyond the y faces included),
  // so that a point outside it is beyond the reach of every part: its cell is the empty one.
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const Strut& st : frame.struts) {
    const Vec3 r = Vec3::Constant(std::max(st.end_radius_m, st.mid_radius_m) + margin_m);
    lo = lo.cwiseMin(st.a_m.cwiseMin(st.b_m) - r);
    hi = hi.cwiseMax(st.a_m.cwiseMax(st.b_m) + r);
  }
  for (const FrameNode& nd : frame.nodes) {
    lo = lo.cwiseMin(nd.centre_m - Vec3::Constant(nd.radius_m + margin_m));
    hi = hi.cwiseMax(nd.centre_m + Vec3::Constant(nd.radius_m + margin_m));
  }
  if (frame.struts.empty() && frame.nodes.empty()) {
    lo = frame.lo_m;
    hi = frame.hi_m;
  }
  m_lo = lo;
  for (int a = 0; a < 3; ++a) m_n[a] = std::max(1, static_cast<int>(std::ceil((hi[a] - lo[a]) * m_inv_cell)));
  m_empty_cell = static_cast<std::size_t>(m_n[0]) * m_n[1] * m_n[2];
  fill(
      frame.struts.size(),
      [&](std::size_t k, Vec3& box_lo, Vec3& box_hi) {
        const Strut& s = frame.struts[k];
        const Vec3 r = Vec3::Constant(std::max(s.end_radius_m, s.mid_radius_m) + margin_m);
        box_lo = s.a_m.cwiseMin(s.b_m) - r;
        box_hi = s.a_m.cwiseMax(s.b_m) + r;
      },
      // A long diagonal strut's box holds many cells it does not come near: keep a cell only
      // if its centre is within reach (radius, margin and half the cell's diagonal) of the axis.
      [&](std::size_t k, const Vec3& centre) {
        const Strut& s = frame.struts[k];
        const double reach = std::max(s.end_radius_m, s.mid_radius_m) + margin_m + 0.8660254037844386 * cell_m;
        return segmentDistance(centre, s.a_m, s.b_m) <= reach;
      },
      m_lo, m_inv_cell, m_n, m_strut_start, m_struts);
  fill(
      frame.nodes.size(),
      [&](std::size_t k, Vec3& box_lo, Vec3& box_hi) {
        const FrameNode& nd = frame.nodes[k];
        box_lo = nd.centre_m - Vec3::Constant(nd.radius_m + margin_m);
        box_hi = nd.centre_m + Vec3::Constant(nd.radius_m + margin_m);
      },
      [](std::size_t, const Vec3&) { return true; }, m_lo, m_inv_cell, m_n, m_node_start, m_nodes);
}

std::size_t FrameGrid::cellOf(const Vec3& p) const {
  std::size_t c[3];
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((p[a] - m_lo[a]) * m_inv_cell);
    if (!(f >= 0.0 && f < m_n[a])) return m_empty_cell;  // outside (or NaN): nothing near
    c[a] = static_cast<std::size_t>(f);
  }
  return (c[2] * static_cast<std::size_t>(m_n[1]) + c[1]) * static_cast<std::size_t>(m_n[0]) + c[0];
}

void FrameGrid::partsWithin(const Vec3& c, double reach, std::vector<std::uint32_t>& out) const {
  for (std::uint32_t k : strutsNear(c)) {
    const Strut& st = m_frame.struts[k];
    if (segmentDistance(c, st.a_m, st.b_m) - std::max(st.end_radius_m, st.mid_radius_m) < reach) out.push_back(k);
  }
  const auto strut_count = static_cast<std::uint32_t>(m_frame.struts.size());
  for (std::uint32_t k : nodesNear(c)) {
    const FrameNode& nd = m_frame.nodes[k];
    if ((c - nd.centre_m).norm() - nd.radius_m < reach) out.push_back(strut_count + k);
  }
}

bool FrameGrid::inside(const Vec3& p) const {
  for (std::uint32_t k : nodesNear(p))
    if (insideNode(m_frame.nodes[k], p)) return true;
  for (std::uint32_t k : strutsNear(p))
    if (insideStrut(m_frame.struts[k], p)) return true;
  return false;
}

}  // namespace poreflow::engine::frame
