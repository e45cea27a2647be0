#include "engine/core/Domain.hpp"

#include <cmath>

#include "engine/core/Error.hpp"

namespace poreflow::engine {

const char* boundaryName(Boundary b) {
  switch (b) {
    case Boundary::Walls:
      return "walls";
    case Boundary::Periodic:
      return "periodic";
    case Boundary::Open:
      return "open";
  }
  return "?";
}

void Box::validate() const {
  static const char* axes[] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(lo_m[a]) || !std::isfinite(hi_m[a]))
      throw InputError(std::string("box: ") + axes[a] + " bounds must be finite numbers");
    if (!(hi_m[a] > lo_m[a])) throw InputError(std::string("box: hi must exceed lo along ") + axes[a]);
  }
}

std::vector<Wall> Box::boundaryWalls() const {
  static const char* axes[] = {"x", "y", "z"};
  std::vector<Wall> walls;
  for (int a = 0; a < 3; ++a) {
    if (boundary[static_cast<std::size_t>(a)] != Boundary::Walls) continue;
    Wall lo;
    lo.name = std::string("box_") + axes[a] + "lo";
    lo.point_m = lo_m;
    lo.normal = Vec3::Unit(a);
    lo.material = wall_material;
    Wall hi = lo;
    hi.name = std::string("box_") + axes[a] + "hi";
    hi.point_m = hi_m;
    hi.normal = -Vec3::Unit(a);
    walls.push_back(lo);
    walls.push_back(hi);
  }
  return walls;
}

}  // namespace poreflow::engine
