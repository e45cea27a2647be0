#include "engine/frame/FrameMesh.hpp"
#include "engine/core/Constants.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>

namespace poreflow::engine::frame {

namespace {

/// Two unit vectors perpendicular to u and to each other.
void basis(const Vec3& u, Vec3& e1, Vec3& e2) {
  const Vec3 t = std::abs(u.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  e1 = u.cross(t).normalized();
  e2 = u.cross(e1);
}

void addFrustumBand(TriangleMesh& m, const Vec3& c0, double r0, const Vec3& c1, double r1, const Vec3& e1,
                    const Vec3& e2, int segments) {
  const std::uint32_t base = static_cast<std::uint32_t>(m.points.size());
  for (int s = 0; s < segments; ++s) {
    const double phi = 2.0 * kPi * s / segments;
    const Vec3 dir = std::cos(phi) * e1 + std::sin(phi) * e2;
    m.points.push_back(c0 + r0 * dir);
    m.points.push_back(c1 + r1 * dir);
  }
  for (int s = 0; s < segments; ++s) {
    const std::uint32_t a = base + 2 * static_cast<std::uint32_t>(s), b = a + 1;
    const std::uint32_t c = base + 2 * static_cast<std::uint32_t>((s + 1) % segments), d = c + 1;
    m.triangles.push_back({a, c, b});
    m.triangles.push_back({b, c, d});
  }
}

/// Unit sphere: an octahedron with each face split into four `levels` times (8 * 4^levels
/// triangles).
TriangleMesh unitSphere(int levels) {
  TriangleMesh s;
  s.points = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
  s.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
    auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      s.points.push_back((s.points[a] + s.points[b]).normalized());
      return mid[key] = static_cast<std::uint32_t>(s.points.size() - 1);
    };
    std::vector<std::array<std::uint32_t, 3>> next;
    for (const auto& t : s.triangles) {
      const std::uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({ab, t[1], bc});
      next.push_back({ca, bc, t[2]});
      next.push_back({ab, bc, ca});
    }
    s.triangles.swap(next);
  }
  return s;
}

/// The plate's top face over the frame's box in x and y: a fan of quads between the hole's rim
/// (radius D_o / 2 + t / 2, where the rim's torus meets the face) and the box's edges, with a ray
/// through each corner of the box so that every quad's outer side lies on one edge.
void addPlateTop(TriangleMesh& m, const OrificePlate& plate, const Vec3& lo, const Vec3& hi, int segments) {
  const double rim = 0.5 * plate.hole_diameter_m + 0.5 * plate.thickness_m;
  const Vec3 c = plate.centre_m;
  std::vector<double> angles;
  for (int s = 0; s < segments; ++s) angles.push_back(2.0 * kPi * s / segments);
  for (double cx : {lo.x(), hi.x()})
    for (double cy : {lo.y(), hi.y()}) {
      double a = std::atan2(cy - c.y(), cx - c.x());
      if (a < 0) a += 2.0 * kPi;
      angles.push_back(a);
    }
  std::sort(angles.begin(), angles.end());
  const std::uint32_t base = static_cast<std::uint32_t>(m.points.size());
  for (double a : angles) {
    const Vec3 dir(std::cos(a), std::sin(a), 0.0);
    // Distance along dir to the box's boundary in x-y.
    double t = 1e300;
    if (dir.x() > 1e-15) t = std::min(t, (hi.x() - c.x()) / dir.x());
    if (dir.x() < -1e-15) t = std::min(t, (lo.x() - c.x()) / dir.x());
    if (dir.y() > 1e-15) t = std::min(t, (hi.y() - c.y()) / dir.y());
    if (dir.y() < -1e-15) t = std::min(t, (lo.y() - c.y()) / dir.y());
    m.points.push_back(c + rim * dir);
    m.points.push_back(c + t * dir);
  }
  const std::uint32_t n = static_cast<std::uint32_t>(angles.size());
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t a = base + 2 * k, b = a + 1, cc = base + 2 * ((k + 1) % n), d = cc + 1;
    if (angles[(k + 1) % n] == angles[k]) continue;  // a corner ray on a segment ray
    m.triangles.push_back({a, b, d});
    m.triangles.push_back({a, d, cc});
  }
}

}  // namespace

TriangleMesh frameSurface(const Frame& frame, int segments, int sphere_levels) {
  TriangleMesh m;
  for (std::size_t k = 0; k < frame.strutCount(); ++k) {
    const Strut& s = frame.struts[k];
    const Vec3 axis = s.b_m - s.a_m;
    const double length = axis.norm();
    if (length <= 0.0) continue;
    Vec3 e1, e2;
    basis(axis / length, e1, e2);
    const Vec3 mid = 0.5 * (s.a_m + s.b_m);
    addFrustumBand(m, s.a_m, s.end_radius_m, mid, s.mid_radius_m, e1, e2, segments);
    addFrustumBand(m, mid, s.mid_radius_m, s.b_m, s.end_radius_m, e1, e2, segments);
  }
  const TriangleMesh unit = unitSphere(sphere_levels);
  for (std::size_t k = 0; k < frame.nodeCount(); ++k) {
    const FrameNode& n = frame.nodes[k];
    const std::uint32_t base = static_cast<std::uint32_t>(m.points.size());
    for (const Vec3& p : unit.points) m.points.push_back(n.centre_m + n.radius_m * p);
    for (const auto& t : unit.triangles) m.triangles.push_back({base + t[0], base + t[1], base + t[2]});
  }
  for (const OrificePlate& plate : frame.plates) addPlateTop(m, plate, frame.lo_m, frame.hi_m, 8 * segments);
  return m;
}

void wrapPeriodicY(TriangleMesh& mesh, double lo_y, double hi_y) {
  const double ly = hi_y - lo_y;
  for (auto& t : mesh.triangles) {
    const double cy = (mesh.points[t[0]].y() + mesh.points[t[1]].y() + mesh.points[t[2]].y()) / 3.0;
    const double shift = cy >= hi_y ? -ly : cy < lo_y ? ly : 0.0;
    if (shift == 0.0) continue;
    for (auto& v : t) {  // its own copies: the points may be shared with unmoved triangles
      mesh.points.push_back(mesh.points[v] + Vec3(0.0, shift, 0.0));
      v = static_cast<std::uint32_t>(mesh.points.size() - 1);
    }
  }
}

void writeStl(const TriangleMesh& mesh, const std::string& path, const std::string& solid_name) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write STL file '" + path + "'");
  std::fprintf(f, "solid %s\n", solid_name.c_str());
  for (const auto& t : mesh.triangles) {
    const Vec3 &a = mesh.points[t[0]], &b = mesh.points[t[1]], &c = mesh.points[t[2]];
    Vec3 n = (b - a).cross(c - a);
    if (n.norm() > 0.0) n.normalize();
    std::fprintf(f, "facet normal %.9g %.9g %.9g\nouter loop\n", n.x(), n.y(), n.z());
    for (const Vec3* p : {&a, &b, &c}) std::fprintf(f, "vertex %.9g %.9g %.9g\n", p->x(), p->y(), p->z());
    std::fputs("endloop\nendfacet\n", f);
  }
  std::fprintf(f, "endsolid %s\n", solid_name.c_str());
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write STL file '" + path + "'");
}

void writeVtk(const TriangleMesh& mesh, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write VTK file '" + path + "'");
  std::fprintf(f, "# vtk DataFile Version 3.0\nporeflow frame\nASCII\nDATASET POLYDATA\nPOINTS %zu double\n",
               mesh.points.size());
  for (const Vec3& p : mesh.points) std::fprintf(f, "%.9g %.9g %.9g\n", p.x(), p.y(), p.z());
  std::fprintf(f, "POLYGONS %zu %zu\n", mesh.triangles.size(), 4 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) std::fprintf(f, "3 %u %u %u\n", t[0], t[1], t[2]);
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write VTK file '" + path + "'");
}

}  // namespace poreflow::engine::frame
