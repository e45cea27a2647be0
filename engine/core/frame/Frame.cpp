#include "engine/core/frame/Frame.hpp"
#include "engine/core/Constants.hpp"

#include <algorithm>
#include <cmath>

namespace poreflow::engine::frame {

double Strut::volume_m3() const {
  const double re = end_radius_m, rm = mid_radius_m;
  return kPi * length_m() * (re * re + re * rm + rm * rm) / 3.0;
}

double Frame::totalStrutLength_m() const {
  double l = 0.0;
  for (std::size_t k = 0; k < strutCount(); ++k) l += struts[k].length_m();
  return l;
}

double Frame::strutVolume_m3() const {
  double v = 0.0;
  for (std::size_t k = 0; k < strutCount(); ++k) v += struts[k].volume_m3();
  return v;
}

StrutRadii strutRadiiForMeanSection(double mean_section_m2, double area_ratio) {
  const double k = std::sqrt(area_ratio);  // r_mid / r_end
  const double end = std::sqrt(3.0 * mean_section_m2 / (kPi * (1.0 + k + k * k)));
  return {end, k * end};
}

bool insideStrut(const Strut& s, const Vec3& p) {
  const Vec3 axis = s.b_m - s.a_m;
  const double length = axis.norm();
  if (length <= 0.0) return false;
  const Vec3 u = axis / length;
  const Vec3 ap = p - s.a_m;
  const double t = ap.dot(u);
  if (t < 0.0 || t > length) return false;
  const double r = s.radiusAt(t, length);
  return (ap - t * u).squaredNorm() < r * r;
}

}  // namespace poreflow::engine::frame
