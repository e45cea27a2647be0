#include "engine/io/ModelSwitchesJson.hpp"

#include <utility>

#include "engine/core/Error.hpp"

namespace poreflow::engine::io {

using json = nlohmann::json;
using Sw = contact::ModelSwitches;

namespace {

/// A two-way choice spelled by name: the paper's first, LIGGGHTS's second.
template <class E>
struct Choice {
  const char* field;
  E Sw::*member;
  const char* names[2];
};

const Choice<Sw::CoulombCap> kCoulombCap{"coulomb_cap", &Sw::coulomb_cap, {"total", "spring"}};
const Choice<Sw::RollingNormalForce> kRollingForce{
    "rolling_normal_force", &Sw::rolling_normal_force, {"total", "elastic"}};
const Choice<Sw::FrameContactRadius> kFrameRadius{
    "frame_contact_radius", &Sw::frame_contact_radius, {"curvature", "sphere"}};
const std::pair<const char*, bool Sw::*> kFlags[] = {{"tensile_normal_force", &Sw::tensile_normal_force},
                                                     {"tangential_dashpot", &Sw::tangential_dashpot},
                                                     {"rolling_guard", &Sw::rolling_guard},
                                                     {"rolling_resists_twist", &Sw::rolling_resists_twist},
                                                     {"frame_nodes", &Sw::frame_nodes}};

template <class E>
bool readChoice(const Choice<E>& c, const json& m, const std::string& path, Sw& sw) {
  if (!m.contains(c.field)) return false;
  const json& v = m[c.field];
  for (int k = 0; k < 2; ++k)
    if (v.is_string() && v.get<std::string>() == c.names[k]) {
      sw.*c.member = static_cast<E>(k);
      return true;
    }
  throw InputError(path + "." + c.field + ": must be \"" + c.names[0] + "\" or \"" + c.names[1] + "\" (got " +
                   v.dump() + ")");
}

}  // namespace

Sw modelSwitchesFrom(const json& m, const std::string& path) {
  if (!m.is_object()) throw InputError(path + ": must be an object (got " + m.dump() + ")");
  Sw sw;
  std::size_t known = 0;
  known += readChoice(kCoulombCap, m, path, sw);
  known += readChoice(kRollingForce, m, path, sw);
  known += readChoice(kFrameRadius, m, path, sw);
  for (const auto& [field, member] : kFlags) {
    if (!m.contains(field)) continue;
    if (!m[field].is_boolean())
      throw InputError(path + "." + field + ": must be true or false (got " + m[field].dump() + ")");
    sw.*member = m[field].get<bool>();
    ++known;
  }
  if (known != m.size())
    for (const auto& [key, v] : m.items())
      if (!modelSwitchesJson(Sw{}).contains(key))
        throw InputError(path + "." + key + ": unknown field (the switches are those of " +
                         modelSwitchesJson(Sw{}).dump() + ")");
  return sw;
}

json modelSwitchesJson(const Sw& sw) {
  json j = json::object();
  j[kCoulombCap.field] = kCoulombCap.names[static_cast<int>(sw.coulomb_cap)];
  j[kRollingForce.field] = kRollingForce.names[static_cast<int>(sw.rolling_normal_force)];
  j[kFrameRadius.field] = kFrameRadius.names[static_cast<int>(sw.frame_contact_radius)];
  for (const auto& [field, member] : kFlags) j[field] = sw.*member;
  return j;
}

}  // namespace poreflow::engine::io
