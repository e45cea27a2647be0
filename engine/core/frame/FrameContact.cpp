#include "engine/core/frame/FrameContact.hpp"

#include "engine/core/frame/FrameGrid.hpp"

#include <algorithm>
#include <cmath>

namespace poreflow::engine::frame {

std::optional<FrameTouch> touchStrut(const Strut& s, const Vec3& c, double r) {
  const Vec3 axis = s.b_m - s.a_m;
  const double length = axis.norm();
  if (length <= 0.0) return std::nullopt;
  const Vec3 u = axis / length;
  const Vec3 ac = c - s.a_m;
  const double t = ac.dot(u);
  if (t <= 0.0 || t >= length) return std::nullopt;
  const Vec3 radial = ac - t * u;
  // Most struts near a sphere are out of reach: reject them before the profile.
  const double reach = std::max(s.end_radius_m, s.mid_radius_m) + r;
  const double rho2 = radial.squaredNorm();
  if (rho2 >= reach * reach) return std::nullopt;
  const double rho = std::sqrt(rho2);
  if (rho <= 0.0) return std::nullopt;  // centre on the axis: no defined normal
  const Vec3 e_rho = radial / rho;
  // The profile in the (t, rho) plane: (0, r_e) -> (L/2, r_m) -> (L, r_e).
  const double half = 0.5 * length;
  const double seg_t[2][2] = {{0.0, half}, {half, length}};
  const double seg_r[2][2] = {{s.end_radius_m, s.mid_radius_m}, {s.mid_radius_m, s.end_radius_m}};
  std::optional<FrameTouch> best;
  double best_gap = 0.0;
  for (int k = 0; k < 2; ++k) {
    const double dt = seg_t[k][1] - seg_t[k][0], dr = seg_r[k][1] - seg_r[k][0];
    const double seg_len = std::sqrt(dt * dt + dr * dr);
    const double along = ((t - seg_t[k][0]) * dt + (rho - seg_r[k][0]) * dr) / (seg_len * seg_len);
    if (along < 0.0 || along > 1.0) continue;                // the nearest point is not on this segment
    const double n_t = -dr / seg_len, n_rho = dt / seg_len;  // outward normal of the segment
    const double gap = (t - seg_t[k][0]) * n_t + (rho - seg_r[k][0]) * n_rho;  // signed distance
    if (gap >= r || (best && gap >= best_gap)) continue;
    const double local_radius = seg_r[k][0] + along * dr;
    const double across = 1.0 / (1.0 / r + n_rho / local_radius);  // n_rho = cos(taper angle)
    best = FrameTouch{r - gap, (n_t * u + n_rho * e_rho).normalized(), std::sqrt(across * r)};
    best_gap = gap;
  }
  // Inside a tapered strut near its middle, the waist is a convex corner of the profile: a
  // point there projects beyond the end of both segments, and its nearest surface point is the
  // waist circle itself, in the radial direction.
  if (!best && s.mid_radius_m < s.end_radius_m && rho < s.radiusAt(t, length)) {
    const double gap = -std::hypot(t - half, rho - s.mid_radius_m);
    const double across = 1.0 / (1.0 / r + 1.0 / s.mid_radius_m);
    best = FrameTouch{r - gap, e_rho, std::sqrt(across * r)};
  }
  return best;
}

std::optional<FrameTouch> touchClosedStrut(const Strut& s, const Vec3& c, double r) {
  const Vec3 axis = s.b_m - s.a_m;
  const double length = axis.norm();
  if (length <= 0.0) return std::nullopt;
  const Vec3 u = axis / length;
  const double t = (c - s.a_m).dot(u);
  if (t > 0.0 && t < length) {
    std::optional<FrameTouch> side = touchStrut(s, c, r);
    const double to_end = std::min(t, length - t);
    // Out through the end's face if the centre lies deeper below the side than below the face;
    // on the axis the side has no normal, but the face has one.
    const bool out_through_end = side ? side->overlap_m - r > to_end
                                      : (c - s.a_m - t * u).squaredNorm() == 0.0 && to_end < s.radiusAt(t, length);
    if (out_through_end) return FrameTouch{r + to_end, t < 0.5 * length ? Vec3(-u) : u, r};
    return side;
  }
  const bool beyond_a = t <= 0.0;
  const double beyond = beyond_a ? -t : t - length;  // distance from the end plane, >= 0
  if (beyond >= r) return std::nullopt;
  const Vec3 out = beyond_a ? Vec3(-u) : u;
  const Vec3 from_end = c - (beyond_a ? s.a_m : s.b_m);
  const Vec3 radial = from_end - from_end.dot(u) * u;
  const double rho = radial.norm();
  if (rho <= s.end_radius_m) return FrameTouch{r - beyond, out, r};             // over the disc's face
  const double d_rho = rho - s.end_radius_m, dist = std::hypot(d_rho, beyond);  // to the rim
  if (dist >= r) return std::nullopt;
  return FrameTouch{r - dist, (d_rho / dist) * (radial / rho) + (beyond / dist) * out, r};
}

std::optional<FrameTouch> touchNode(const FrameNode& n, const Vec3& c, double r) {
  const Vec3 d = c - n.centre_m;
  const double dist = d.norm();
  const double overlap = r + n.radius_m - dist;
  if (overlap <= 0.0 || dist <= 0.0) return std::nullopt;
  return FrameTouch{overlap, d / dist, r * n.radius_m / (r + n.radius_m)};
}

std::optional<FrameTouch> touchPlate(const OrificePlate& plate, const Vec3& c, double r) {
  const double half_t = 0.5 * plate.thickness_m;
  const double z_mid = plate.centre_m.z() - half_t;
  if (!reachesPlateSlab(plate, c.z(), r)) return std::nullopt;
  const double dz = c.z() - z_mid;
  const Vec3 radial(c.x() - plate.centre_m.x(), c.y() - plate.centre_m.y(), 0.0);
  const double rho = radial.norm();
  const double rim = 0.5 * plate.hole_diameter_m + half_t;  // the tube's centre circle
  if (rho >= rim) {                                         // over a face
    const double overlap = half_t + r - std::abs(dz);
    return FrameTouch{overlap, Vec3(0, 0, dz >= 0.0 ? 1.0 : -1.0), r};
  }
  // The rim: nearest point on the tube, in the plane through c and the axis.
  const Vec3 e_rho = rho > 0.0 ? Vec3(radial / rho) : Vec3::UnitX();
  const double d_rho = rho - rim, dist = std::hypot(d_rho, dz);
  const double overlap = r + half_t - dist;
  if (overlap <= 0.0 || dist <= 0.0) return std::nullopt;
  const Vec3 normal = (d_rho / dist) * e_rho + Vec3(0, 0, dz / dist);
  const double across = 1.0 / (1.0 / r + 1.0 / half_t);
  const double along = rim > 1.01 * r ? std::min(100.0 * r, 1.0 / (1.0 / r - 1.0 / rim)) : 100.0 * r;
  return FrameTouch{overlap, normal, std::sqrt(across * along)};
}

bool sphereOverlapsFrame(const Frame& frame, const FrameGrid& grid, const Vec3& c, double r) {
  for (std::uint32_t k : grid.nodesNear(c))
    if (touchNode(frame.nodes[k], c, r)) return true;
  for (std::uint32_t k : grid.strutsNear(c))
    if (touchStrut(frame.struts[k], c, r)) return true;
  for (const OrificePlate& plate : frame.plates)
    if (touchPlate(plate, c, r)) return true;
  return false;
}

}  // namespace poreflow::engine::frame
