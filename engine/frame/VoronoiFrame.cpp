#include "engine/frame/VoronoiFrame.hpp"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "engine/core/Error.hpp"
#include "engine/core/Rng.hpp"

namespace poreflow::engine::frame {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<std::size_t, Kernel>;
using Tds = CGAL::Triangulation_data_structure_3<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_3<Kernel, Tds>;
using Point = Kernel::Point_3;

const char* const kAxis[3] = {"x", "y", "z"};

/// A convex polyhedron as its faces, each a convex polygon.
using Polygon = std::vector<Vec3>;
using Polyhedron = std::vector<Polygon>;

Polyhedron boxPolyhedron(const Vec3& lo, const Vec3& hi) {
  auto corner = [&](int i) { return Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()); };
  const int faces[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  Polyhedron p;
  for (const auto& f : faces) p.push_back({corner(f[0]), corner(f[1]), corner(f[2]), corner(f[3])});
  return p;
}

/// Keeps the part of P where n.x <= c, closing the cut with a new face.
void clip(Polyhedron& poly, const Vec3& n, double c) {
  const double tol = 1e-12 * n.norm();
  Polyhedron out;
  std::vector<Vec3> cut;  // points on the plane, the new face's corners
  for (const Polygon& f : poly) {
    Polygon kept;
    for (std::size_t k = 0; k < f.size(); ++k) {
      const Vec3& p = f[k];
      const Vec3& q = f[(k + 1) % f.size()];
      const double dp = n.dot(p) - c, dq = n.dot(q) - c;
      if (dp <= tol) kept.push_back(p);
      if (dp <= tol && std::abs(dp) <= tol) cut.push_back(p);
      if ((dp < -tol && dq > tol) || (dp > tol && dq < -tol)) {
        const Vec3 x = p + (dp / (dp - dq)) * (q - p);
        kept.push_back(x);
        cut.push_back(x);
      }
    }
    if (kept.size() >= 3) out.push_back(kept);
  }
  if (cut.size() >= 3) {
    // Order the cut's corners around their centroid, in the plane, and drop repeats.
    Vec3 centre = Vec3::Zero();
    for (const Vec3& x : cut) centre += x;
    centre /= static_cast<double>(cut.size());
    const Vec3 u = n.normalized();
    Vec3 e1 = u.cross(std::abs(u.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).normalized();
    const Vec3 e2 = u.cross(e1);
    std::sort(cut.begin(), cut.end(), [&](const Vec3& a, const Vec3& b) {
      return std::atan2((a - centre).dot(e2), (a - centre).dot(e1)) <
             std::atan2((b - centre).dot(e2), (b - centre).dot(e1));
    });
    Polygon face;
    for (const Vec3& x : cut)
      if (face.empty() || (x - face.back()).norm() > 1e-12) face.push_back(x);
    while (face.size() > 1 && (face.front() - face.back()).norm() <= 1e-12) face.pop_back();
    if (face.size() >= 3) out.push_back(face);
  }
  poly.swap(out);
}

double polyhedronVolume(const Polyhedron& poly) {
  Vec3 ref = Vec3::Zero();
  std::size_t count = 0;
  for (const Polygon& f : poly)
    for (const Vec3& x : f) {
      ref += x;
      ++count;
    }
  ref /= static_cast<double>(std::max<std::size_t>(count, 1));
  double v = 0.0;
  for (const Polygon& f : poly)
    for (std::size_t k = 1; k + 1 < f.size(); ++k)
      v += std::abs((f[0] - ref).dot((f[k] - ref).cross(f[k + 1] - ref))) / 6.0;
  return v;
}

/// Points closer than ~10 nm are one: the same Voronoi vertex computed from different cells
/// differs by rounding only (~1e-16 m).
struct PointKey {
  std::int64_t c[3];
  bool operator<(const PointKey& o) const { return std::lexicographical_compare(c, c + 3, o.c, o.c + 3); }
  bool operator==(const PointKey& o) const { return c[0] == o.c[0] && c[1] == o.c[1] && c[2] == o.c[2]; }
};
PointKey keyOf(const Vec3& p) {
  PointKey k;
  for (int a = 0; a < 3; ++a) k.c[a] = static_cast<std::int64_t>(std::llround(p[a] * 1e8));
  return k;
}

}  // namespace

void FrameSpec::validate() const {
  const double spacing[3] = {spacing_x_m, spacing_y_m, spacing_z_m};
  for (int a = 0; a < 3; ++a) {
    std::ostringstream os;
    if (!(std::isfinite(box_m[a]) && box_m[a] > 0.0)) {
      os << "frame: L" << kAxis[a] << " must be a positive length (got " << box_m[a] * 1e3 << " mm)";
      throw InputError(os.str());
    }
    if (!(std::isfinite(spacing[a]) && spacing[a] >= 1e-3 * (1 - 1e-12) && spacing[a] <= 1.5e-3 * (1 + 1e-12))) {
      os << "frame: the lattice spacing along " << kAxis[a] << " must lie in [1, 1.5] mm (got " << spacing[a] * 1e3
         << " mm)";
      throw InputError(os.str());
    }
    if (std::round(box_m[a] / spacing[a]) < 3) {
      os << "frame: the box must hold at least three cells along " << kAxis[a] << " (L" << kAxis[a] << " = "
         << box_m[a] * 1e3 << " mm with spacing " << spacing[a] * 1e3 << " mm holds "
         << std::round(box_m[a] / spacing[a]) << ")";
      throw InputError(os.str());
    }
    if (std::round(box_m[a] / spacing[a]) > 1000) {
      os << "frame: more than 1000 cells along " << kAxis[a] << " is not a frame this tool builds";
      throw InputError(os.str());
    }
  }
  double cells = 1.0;
  for (int a = 0; a < 3; ++a) cells *= std::round(box_m[a] / spacing[a]);
  if (cells > static_cast<double>(kMaxFrameCells)) {
    std::ostringstream os;
    os << "frame: " << static_cast<long long>(cells) << " cells (" << box_m[0] * 1e3 << " x " << box_m[1] * 1e3 << " x "
       << box_m[2] * 1e3 << " mm), more than the " << kMaxFrameCells
       << " this tool builds (memory grows ~7 kB and the build ~0.15 ms per cell)";
    throw InputError(os.str());
  }
  if (!(std::isfinite(mid_to_end_area_ratio) && mid_to_end_area_ratio > 0.0 && mid_to_end_area_ratio <= 1.0))
    throw InputError("frame: S_min/S_max must lie in (0, 1]");
  if (!(std::isfinite(mean_section_m2) && mean_section_m2 > 0.0))
    throw InputError("frame: the mean strut section S must be a positive area");
  // A strut as thick as a cell leaves no pore: refuse an end diameter beyond half the smallest
  // spacing (the default is 0.13 mm in 1 mm cells).
  const StrutRadii r = strutRadiiForMeanSection(mean_section_m2, mid_to_end_area_ratio);
  const double smallest = std::min({spacing_x_m, spacing_y_m, spacing_z_m});
  if (2.0 * r.end_m > 0.5 * smallest) {
    std::ostringstream os;
    os << "frame: struts of section " << mean_section_m2 * 1e6 << " mm^2 (end diameter " << 2e3 * r.end_m
       << " mm) are too thick for cells of " << smallest * 1e3 << " mm (at most half the spacing)";
    throw InputError(os.str());
  }
}

Lattice latticeOf(const FrameSpec& spec) {
  const double spacing[3] = {spec.spacing_x_m, spec.spacing_y_m, spec.spacing_z_m};
  Lattice l{};
  for (int a = 0; a < 3; ++a) {
    l.cells[a] = static_cast<int>(std::round(spec.box_m[a] / spacing[a]));
    l.spacing_m[a] = spec.box_m[a] / l.cells[a];
  }
  return l;
}

Frame buildVoronoiFrame(const FrameSpec& spec) {
  spec.validate();
  const Lattice lattice = latticeOf(spec);
  Frame frame;
  frame.lo_m = Vec3::Zero();
  frame.hi_m = spec.box_m;
  const double r_m = std::min({lattice.spacing_m[0], lattice.spacing_m[1], lattice.spacing_m[2]}) / 3.0;
  Rng rng(spec.seed);
  for (int k = 0; k < lattice.cells[2]; ++k)
    for (int j = 0; j < lattice.cells[1]; ++j)
      for (int i = 0; i < lattice.cells[0]; ++i) {
        const int idx[3] = {i, j, k};
        Vec3 p;
        for (int a = 0; a < 3; ++a) p[a] = (idx[a] + 0.5) * lattice.spacing_m[a] + r_m * (2.0 * rng.uniform() - 1.0);
        frame.seeds_m.push_back(p);
      }

  // Periodic in y: the seeds' images at y -+ Ly take part in the triangulation, so that the
  // cells near the y faces continue across them.
  const std::size_t n_seeds = frame.seeds_m.size();
  const double ly = spec.box_m.y();
  std::vector<Vec3> all = frame.seeds_m;
  if (spec.periodic_y)
    for (double shift : {-ly, ly})
      for (std::size_t k = 0; k < n_seeds; ++k) all.push_back(frame.seeds_m[k] + Vec3(0, shift, 0));
  std::vector<std::pair<Point, std::size_t>> points;
  points.reserve(all.size());
  for (std::size_t k = 0; k < all.size(); ++k) points.emplace_back(Point(all[k].x(), all[k].y(), all[k].z()), k);
  const Delaunay dt(points.begin(), points.end());

  // Each seed's cell: the box cut by the bisector planes with its Delaunay neighbours. The
  // struts are the edges of all cells, those on the box faces included (see the header). With
  // periodic y the box is not cut in y (the images bound the cells there), and every edge and
  // vertex is moved by a multiple of Ly to where its midpoint lies in [0, Ly): the copies of
  // one edge from cells on both sides of the boundary are then one strut.
  auto wrapShift = [&](const Vec3& mid) {
    return spec.periodic_y ? Vec3(0, -ly * std::floor(mid.y() / ly), 0) : Vec3::Zero();
  };
  const StrutRadii radii = strutRadiiForMeanSection(spec.mean_section_m2, spec.mid_to_end_area_ratio);
  std::map<std::pair<PointKey, PointKey>, std::pair<Vec3, Vec3>> edges;
  std::map<PointKey, Vec3> vertices;
  frame.cell_volumes_m3.assign(n_seeds, 0.0);
  std::vector<Delaunay::Vertex_handle> neighbours;
  Vec3 cell_lo = frame.lo_m, cell_hi = frame.hi_m;
  if (spec.periodic_y) {
    cell_lo.y() -= ly;
    cell_hi.y() += ly;
  }
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v) {
    const std::size_t k = v->info();
    if (k >= n_seeds) continue;  // an image: its cell is its original's
    const Vec3& s = all[k];
    Polyhedron cell = boxPolyhedron(cell_lo, cell_hi);
    neighbours.clear();
    dt.finite_adjacent_vertices(v, std::back_inserter(neighbours));
    for (const auto& w : neighbours) {
      const Vec3& q = all[w->info()];
      const Vec3 n = q - s;
      clip(cell, n, n.dot(0.5 * (s + q)));
    }
    frame.cell_volumes_m3[k] = polyhedronVolume(cell);
    for (const Polygon& f : cell)
      for (std::size_t e = 0; e < f.size(); ++e) {
        const Vec3 shift = wrapShift(0.5 * (f[e] + f[(e + 1) % f.size()]));
        const Vec3 p = f[e] + shift, q = f[(e + 1) % f.size()] + shift;
        PointKey kp = keyOf(p), kq = keyOf(q);
        if (kp == kq) continue;  // a sliver edge of rounding size
        vertices.emplace(keyOf(p + wrapShift(p)), p + wrapShift(p));
        vertices.emplace(keyOf(q + wrapShift(q)), q + wrapShift(q));
        if (kq < kp) std::swap(kp, kq);
        edges.emplace(std::make_pair(kp, kq), std::make_pair(p, q));
      }
  }
  for (const auto& [key, ends] : edges) frame.struts.push_back({ends.first, ends.second, radii.end_m, radii.mid_m});
  for (const auto& [key, p] : vertices) frame.nodes.push_back({p, radii.end_m});
  frame.periodic_y = spec.periodic_y;
  frame.frame_struts = frame.struts.size();
  frame.frame_nodes = frame.nodes.size();
  if (spec.periodic_y) {
    // Images of the parts within reach of a y face, for the contact and the volume sampling
    // near the faces (a particle or a sample at y ~ 0 meets the struts at y ~ Ly).
    const double reach = kPeriodicImageReach_m;
    for (std::size_t k = 0; k < frame.frame_struts; ++k) {
      const Strut st = frame.struts[k];
      const double lo = std::min(st.a_m.y(), st.b_m.y()) - st.end_radius_m,
                   hi = std::max(st.a_m.y(), st.b_m.y()) + st.end_radius_m;
      if (hi > ly - reach)
        frame.struts.push_back({st.a_m - Vec3(0, ly, 0), st.b_m - Vec3(0, ly, 0), st.end_radius_m, st.mid_radius_m});
      if (lo < reach)
        frame.struts.push_back({st.a_m + Vec3(0, ly, 0), st.b_m + Vec3(0, ly, 0), st.end_radius_m, st.mid_radius_m});
    }
    for (std::size_t k = 0; k < frame.frame_nodes; ++k) {
      const FrameNode nd = frame.nodes[k];
      if (nd.centre_m.y() + nd.radius_m > ly - reach)
        frame.nodes.push_back({nd.centre_m - Vec3(0, ly, 0), nd.radius_m});
      if (nd.centre_m.y() - nd.radius_m < reach) frame.nodes.push_back({nd.centre_m + Vec3(0, ly, 0), nd.radius_m});
    }
  }
  return frame;
}

}  // namespace poreflow::engine::frame
