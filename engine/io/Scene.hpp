#pragma once
/// @file Scene.hpp
/// A JSON scene (schema/scene.schema.json): materials, box and boundaries, walls, particles or a
/// random insertion, gravity, dt, steps, model switches and trajectory output. Parsing checks
/// every field and refuses unknown ones, naming the field's path.
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "engine/core/Insertion.hpp"
#include "engine/core/Simulation.hpp"

namespace poreflow::engine {

struct SceneParticle {
  Vec3 position_m, velocity_m_per_s, omega_rad_per_s;
  double radius_m;
  MaterialIndex material;
};

struct TrajectoryOutput {
  enum class Format { Csv, JsonLines };
  std::uint64_t every = 1;            ///< write every k steps (and the first and last step)
  std::vector<ParticleId> particles;  ///< ids to write; empty means all
  Format format = Format::Csv;
};

struct VtkOutput {
  std::uint64_t every = 0;  ///< 0: no VTK output
  std::string prefix;       ///< files <prefix>_<step>.vtk
};

struct Scene {
  SimulationConfig config;
  std::vector<SceneParticle> particles;
  std::optional<InsertionSpec> insert;
  std::uint64_t steps = 0;
  int threads = 1;
  /// Largest impact speed expected [m/s], for the default dt (TimeStep.hpp).
  double expected_impact_speed_m_per_s = 1.0;
  bool dt_given = false;
  TrajectoryOutput output;
  VtkOutput vtk;
};

/// Parses and validates a scene. Throws InputError whose message starts with the field's path,
/// e.g. "scene.materials[0].e: must lie in (0, 1]" or "scene.box: unknown field 'size'".
Scene parseScene(const nlohmann::json& j);
Scene parseSceneText(const std::string& text);

/// The scene's JSON Schema (schema/scene.schema.json, compiled in).
const std::string& sceneSchemaText();

/// The keys the parser accepts, per object path ("scene", "scene.box", ...), so a test can hold
/// the schema and the parser to the same fields.
const std::map<std::string, std::set<std::string>>& sceneFieldNames();

}  // namespace poreflow::engine
