#include "engine/io/Scene.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "engine/core/Error.hpp"
#include "engine/core/TimeStep.hpp"
#include "engine/io/JsonInput.hpp"
#include "engine/io/ModelSwitchesJson.hpp"

namespace poreflow::engine {

using nlohmann::json;

namespace {

std::set<std::string> switchNames() {
  std::set<std::string> names;
  const json all = io::modelSwitchesJson(contact::ModelSwitches{});
  for (const auto& [name, v] : all.items()) names.insert(name);
  return names;
}

}  // namespace

const std::map<std::string, std::set<std::string>>& sceneFieldNames() {
  static const std::map<std::string, std::set<std::string>> fields = {
      {"scene",
       {"materials", "box", "walls", "particles", "insert", "gravity_m_per_s2", "dt_s", "expected_impact_speed_m_per_s",
        "steps", "threads", "seed", "skin_m", "max_overlap_fraction", "model", "output", "vtk"}},
      {"scene.materials[]", {"name", "E_Pa", "nu", "rho_kg_m3", "e", "mu_s", "mu_r"}},
      {"scene.box", {"lo_m", "hi_m", "boundaries", "wall_material"}},
      {"scene.walls[]", {"name", "point_m", "normal", "velocity_m_per_s", "material"}},
      {"scene.particles[]", {"position_m", "velocity_m_per_s", "omega_rad_per_s", "radius_m", "material"}},
      {"scene.insert", {"count", "radius_m", "material", "region_lo_m", "region_hi_m", "gap_fraction"}},
      {"scene.model", switchNames()},
      {"scene.output", {"every", "particles", "format"}},
      {"scene.vtk", {"every", "prefix"}},
  };
  return fields;
}

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& msg) { throw InputError(path + ": " + msg); }

void checkFields(const json& j, const std::string& path, const std::string& schema_key) {
  if (!j.is_object()) fail(path, "expected an object");
  const auto& allowed = sceneFieldNames().at(schema_key);
  for (const auto& [k, v] : j.items())
    if (!allowed.count(k)) fail(path, "unknown field '" + k + "'");
}

double number(const json& j, const std::string& path) {
  if (!j.is_number()) fail(path, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(path, "must be finite");
  return v;
}

double positive(const json& j, const std::string& path) {
  const double v = number(j, path);
  if (!(v > 0)) fail(path, "must be positive");
  return v;
}

std::uint64_t count(const json& j, const std::string& path, std::uint64_t min, std::uint64_t max) {
  if (!j.is_number_integer() || (j.is_number_integer() && !j.is_number_unsigned() && j.get<std::int64_t>() < 0))
    fail(path, "expected a non-negative integer");
  const auto v = j.get<std::uint64_t>();
  if (v < min || v > max) fail(path, "must lie in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  return v;
}

Vec3 vec3(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 3) fail(path, "expected an array of 3 numbers");
  return {number(j[0], path + "[0]"), number(j[1], path + "[1]"), number(j[2], path + "[2]")};
}

std::string text(const json& j, const std::string& path) {
  if (!j.is_string()) fail(path, "expected a string");
  return j.get<std::string>();
}

MaterialIndex materialRef(const json& j, const std::string& path, const std::vector<Material>& materials) {
  const std::string name = text(j, path);
  for (std::size_t k = 0; k < materials.size(); ++k)
    if (materials[k].name == name) return static_cast<MaterialIndex>(k);
  fail(path, "no material named '" + name + "'");
}

Material parseMaterial(const json& j, const std::string& path) {
  checkFields(j, path, "scene.materials[]");
  Material m;
  if (!j.contains("name")) fail(path, "missing field 'name'");
  m.name = text(j["name"], path + ".name");
  auto get = [&](const char* key, double& out) {
    if (j.contains(key)) out = number(j[key], path + "." + key);
  };
  get("E_Pa", m.youngs_modulus_Pa);
  get("nu", m.poisson_ratio);
  get("rho_kg_m3", m.density_kg_m3);
  get("e", m.restitution);
  get("mu_s", m.sliding_friction);
  get("mu_r", m.rolling_friction);
  try {
    m.validate();
  } catch (const InputError& e) {
    fail(path, e.what());
  }
  return m;
}

Boundary parseBoundary(const json& j, const std::string& path) {
  const std::string s = text(j, path);
  if (s == "walls") return Boundary::Walls;
  if (s == "periodic") return Boundary::Periodic;
  if (s == "open") return Boundary::Open;
  fail(path, "expected \"walls\", \"periodic\" or \"open\", got \"" + s + "\"");
}

void parseMaterials(const json& j, std::vector<Material>& materials) {
  if (!j.contains("materials") || !j["materials"].is_array() || j["materials"].empty())
    fail("scene.materials", "expected a non-empty array of materials");
  for (std::size_t k = 0; k < j["materials"].size(); ++k) {
    const std::string path = "scene.materials[" + std::to_string(k) + "]";
    materials.push_back(parseMaterial(j["materials"][k], path));
    for (std::size_t q = 0; q < k; ++q)
      if (materials[q].name == materials[k].name)
        fail(path + ".name", "duplicate material name '" + materials[k].name + "'");
  }
}

void parseBox(const json& b, const std::vector<Material>& materials, Box& box) {
  checkFields(b, "scene.box", "scene.box");
  if (!b.contains("lo_m") || !b.contains("hi_m")) fail("scene.box", "needs lo_m and hi_m");
  box.lo_m = vec3(b["lo_m"], "scene.box.lo_m");
  box.hi_m = vec3(b["hi_m"], "scene.box.hi_m");
  for (int a = 0; a < 3; ++a)
    if (!(box.hi_m[a] > box.lo_m[a])) fail("scene.box.hi_m[" + std::to_string(a) + "]", "must exceed lo_m");
  if (b.contains("boundaries")) {
    const json& bd = b["boundaries"];
    if (!bd.is_array() || bd.size() != 3) fail("scene.box.boundaries", "expected 3 strings (x, y, z)");
    for (std::size_t a = 0; a < 3; ++a)
      box.boundary[a] = parseBoundary(bd[a], "scene.box.boundaries[" + std::to_string(a) + "]");
  }
  if (b.contains("wall_material"))
    box.wall_material = materialRef(b["wall_material"], "scene.box.wall_material", materials);
}

Wall parseWall(const json& w, std::size_t k, const std::vector<Material>& materials) {
  const std::string path = "scene.walls[" + std::to_string(k) + "]";
  checkFields(w, path, "scene.walls[]");
  Wall wall;
  wall.name = w.contains("name") ? text(w["name"], path + ".name") : "wall" + std::to_string(k);
  if (!w.contains("point_m") || !w.contains("normal")) fail(path, "needs point_m and normal");
  wall.point_m = vec3(w["point_m"], path + ".point_m");
  wall.normal = vec3(w["normal"], path + ".normal");
  if (wall.normal.norm() < 1e-12) fail(path + ".normal", "must be non-zero");
  wall.normal.normalize();
  if (w.contains("velocity_m_per_s")) wall.velocity_m_per_s = vec3(w["velocity_m_per_s"], path + ".velocity_m_per_s");
  if (w.contains("material")) wall.material = materialRef(w["material"], path + ".material", materials);
  return wall;
}

void parseWalls(const json& j, const std::vector<Material>& materials, std::vector<Wall>& walls) {
  if (!j.contains("walls")) return;
  if (!j["walls"].is_array()) fail("scene.walls", "expected an array");
  for (std::size_t k = 0; k < j["walls"].size(); ++k) walls.push_back(parseWall(j["walls"][k], k, materials));
}

/// The smallest sphere of the scene (given or to be inserted): the default dt and the limit on a
/// given one come from its Rayleigh time.
struct SmallestSphere {
  double radius_m = std::numeric_limits<double>::infinity();
  MaterialIndex material = 0;

  void consider(double r_m, MaterialIndex m) {
    if (r_m < radius_m) {
      radius_m = r_m;
      material = m;
    }
  }
  bool any() const { return std::isfinite(radius_m); }
};

SceneParticle parseParticle(const json& p, const std::string& path, const std::vector<Material>& materials) {
  checkFields(p, path, "scene.particles[]");
  SceneParticle sp{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.0, 0};
  if (!p.contains("position_m") || !p.contains("radius_m")) fail(path, "needs position_m and radius_m");
  sp.position_m = vec3(p["position_m"], path + ".position_m");
  sp.radius_m = positive(p["radius_m"], path + ".radius_m");
  if (p.contains("velocity_m_per_s")) sp.velocity_m_per_s = vec3(p["velocity_m_per_s"], path + ".velocity_m_per_s");
  if (p.contains("omega_rad_per_s")) sp.omega_rad_per_s = vec3(p["omega_rad_per_s"], path + ".omega_rad_per_s");
  if (p.contains("material")) sp.material = materialRef(p["material"], path + ".material", materials);
  return sp;
}

void parseParticles(const json& j, const std::vector<Material>& materials, std::vector<SceneParticle>& particles,
                    SmallestSphere& smallest) {
  if (!j.contains("particles")) return;
  if (!j["particles"].is_array()) fail("scene.particles", "expected an array");
  for (std::size_t k = 0; k < j["particles"].size(); ++k) {
    const SceneParticle sp = parseParticle(j["particles"][k], "scene.particles[" + std::to_string(k) + "]", materials);
    smallest.consider(sp.radius_m, sp.material);
    particles.push_back(sp);
  }
}

InsertionSpec parseInsert(const json& in, const std::vector<Material>& materials) {
  checkFields(in, "scene.insert", "scene.insert");
  InsertionSpec spec;
  for (const char* key : {"count", "radius_m", "region_lo_m", "region_hi_m"})
    if (!in.contains(key)) fail("scene.insert", std::string("missing field '") + key + "'");
  spec.count = count(in["count"], "scene.insert.count", 1, 10000000);
  spec.radius_m = positive(in["radius_m"], "scene.insert.radius_m");
  spec.region_lo_m = vec3(in["region_lo_m"], "scene.insert.region_lo_m");
  spec.region_hi_m = vec3(in["region_hi_m"], "scene.insert.region_hi_m");
  if (in.contains("material")) spec.material = materialRef(in["material"], "scene.insert.material", materials);
  if (in.contains("gap_fraction")) {
    spec.gap_fraction = number(in["gap_fraction"], "scene.insert.gap_fraction");
    if (spec.gap_fraction < 0) fail("scene.insert.gap_fraction", "must be >= 0");
  }
  return spec;
}

/// Gravity, the expected impact speed, steps, threads, seed, skin, overlap limit and model.
void parseRunSettings(const json& j, Scene& s) {
  auto& c = s.config;
  if (j.contains("gravity_m_per_s2")) c.gravity_m_per_s2 = vec3(j["gravity_m_per_s2"], "scene.gravity_m_per_s2");
  if (j.contains("expected_impact_speed_m_per_s"))
    s.expected_impact_speed_m_per_s =
        positive(j["expected_impact_speed_m_per_s"], "scene.expected_impact_speed_m_per_s");
  if (!j.contains("steps")) fail("scene", "missing field 'steps'");
  s.steps = count(j["steps"], "scene.steps", 0, 1000000000000ULL);
  if (j.contains("threads")) s.threads = static_cast<int>(count(j["threads"], "scene.threads", 1, 256));
  if (j.contains("seed")) c.seed = count(j["seed"], "scene.seed", 0, std::numeric_limits<std::uint64_t>::max());
  if (j.contains("skin_m")) {
    c.skin_m = number(j["skin_m"], "scene.skin_m");
    if (c.skin_m < 0) fail("scene.skin_m", "must be >= 0");
  }
  if (j.contains("max_overlap_fraction")) {
    c.max_overlap_fraction = number(j["max_overlap_fraction"], "scene.max_overlap_fraction");
    if (!(c.max_overlap_fraction > 0 && c.max_overlap_fraction <= 1))
      fail("scene.max_overlap_fraction", "must lie in (0, 1]");
  }
  if (j.contains("model")) {
    const json& m = j["model"];
    checkFields(m, "scene.model", "scene.model");
    c.model = io::modelSwitchesFrom(m, "scene.model");
  }
}

/// dt_s as given, held to the Rayleigh time of the smallest sphere; else the default for it.
void parseTimeStep(const json& j, const SmallestSphere& smallest, Scene& s) {
  auto& c = s.config;
  if (j.contains("dt_s")) {
    c.dt_s = positive(j["dt_s"], "scene.dt_s");
    s.dt_given = true;
    if (smallest.any()) {
      const double limit = rayleighTime(smallest.radius_m, c.materials[smallest.material]);
      if (c.dt_s > limit)
        fail("scene.dt_s", "exceeds the stability limit, the Rayleigh time " + std::to_string(limit) +
                               " s of the smallest sphere (radius " + std::to_string(smallest.radius_m) +
                               " m); use about 0.2 of it");
    }
  } else {
    if (!smallest.any()) fail("scene.dt_s", "required when the scene has no particles");
    c.dt_s = defaultTimeStep(smallest.radius_m, c.materials[smallest.material], s.expected_impact_speed_m_per_s);
  }
}

TrajectoryOutput parseOutput(const json& o) {
  checkFields(o, "scene.output", "scene.output");
  TrajectoryOutput out;
  if (o.contains("every")) out.every = count(o["every"], "scene.output.every", 1, 1000000000000ULL);
  if (o.contains("particles")) {
    if (!o["particles"].is_array()) fail("scene.output.particles", "expected an array of particle ids");
    for (std::size_t k = 0; k < o["particles"].size(); ++k)
      out.particles.push_back(
          static_cast<ParticleId>(count(o["particles"][k], "scene.output.particles[" + std::to_string(k) + "]", 0,
                                        std::numeric_limits<ParticleId>::max())));
  }
  if (o.contains("format")) {
    const std::string f = text(o["format"], "scene.output.format");
    if (f == "csv") out.format = TrajectoryOutput::Format::Csv;
    else if (f == "jsonl") out.format = TrajectoryOutput::Format::JsonLines;
    else fail("scene.output.format", "expected \"csv\" or \"jsonl\", got \"" + f + "\"");
  }
  return out;
}

VtkOutput parseVtk(const json& v) {
  checkFields(v, "scene.vtk", "scene.vtk");
  if (!v.contains("every") || !v.contains("prefix")) fail("scene.vtk", "needs every and prefix");
  VtkOutput vtk;
  vtk.every = count(v["every"], "scene.vtk.every", 1, 1000000000000ULL);
  vtk.prefix = text(v["prefix"], "scene.vtk.prefix");
  return vtk;
}

}  // namespace

// The sections in the order they are checked: the first bad field found is the one named.
Scene parseScene(const json& j) {
  Scene s;
  checkFields(j, "scene", "scene");
  auto& c = s.config;
  parseMaterials(j, c.materials);
  if (!j.contains("box")) fail("scene", "missing field 'box'");
  parseBox(j["box"], c.materials, c.box);
  parseWalls(j, c.materials, c.walls);
  SmallestSphere smallest;
  parseParticles(j, c.materials, s.particles, smallest);
  if (j.contains("insert")) {
    s.insert = parseInsert(j["insert"], c.materials);
    smallest.consider(s.insert->radius_m, s.insert->material);
  }
  parseRunSettings(j, s);
  parseTimeStep(j, smallest, s);
  if (j.contains("output")) s.output = parseOutput(j["output"]);
  if (j.contains("vtk")) s.vtk = parseVtk(j["vtk"]);
  try {
    c.validate();
  } catch (const InputError& e) {
    fail("scene", e.what());
  }
  return s;
}

Scene parseSceneText(const std::string& text) { return parseScene(parseJsonStrict(text, "scene")); }

}  // namespace poreflow::engine
