// Scene parsing: every field checked and named; the schema and the parser agree.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/core/Error.hpp"
#include "engine/io/Scene.hpp"
#include "engine/io/SceneRunner.hpp"
#include "engine/io/VtkWriter.hpp"

using namespace poreflow::engine;
using nlohmann::json;

namespace {

json minimalScene() {
  return json::parse(R"({
    "materials": [{"name": "glass", "e": 0.6, "mu_s": 0.3}],
    "box": {"lo_m": [0, 0, 0], "hi_m": [0.002, 0.002, 0.002], "boundaries": ["walls", "periodic", "walls"]},
    "particles": [{"position_m": [0.001, 0.001, 0.0002], "velocity_m_per_s": [0, 0, -0.1], "radius_m": 0.00015}],
    "gravity_m_per_s2": [0, 0, 0],
    "dt_s": 1e-7,
    "steps": 100
  })");
}

std::string errorOf(const json& j) {
  try {
    parseScene(j);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Scene, MinimalSceneParses) {
  const Scene s = parseScene(minimalScene());
  EXPECT_EQ(s.particles.size(), 1u);
  EXPECT_EQ(s.config.box.boundary[1], Boundary::Periodic);
  EXPECT_EQ(s.config.dt_s, 1e-7);
  EXPECT_TRUE(s.config.model.tensile_normal_force);
  EXPECT_TRUE(s.config.model.tangential_dashpot);
}

TEST(Scene, BadFieldsAreNamed) {
  json j = minimalScene();
  j["materials"][0]["e"] = 1.5;
  EXPECT_NE(errorOf(j).find("scene.materials[0]"), std::string::npos) << errorOf(j);
  j = minimalScene();
  j["materials"][0]["mu_s"] = -0.1;
  EXPECT_NE(errorOf(j).find("mu_s"), std::string::npos);
  j = minimalScene();
  j["particles"][0]["radius_m"] = -1e-4;
  EXPECT_NE(errorOf(j).find("scene.particles[0].radius_m"), std::string::npos);
  j = minimalScene();
  j["dt_s"] = 0;
  EXPECT_NE(errorOf(j).find("scene.dt_s"), std::string::npos);
  j = minimalScene();
  j["dt_s"] = 1e-3;  // above the Rayleigh time
  EXPECT_NE(errorOf(j).find("stability limit"), std::string::npos);
  j = minimalScene();
  j["box"]["size"] = 3;
  EXPECT_NE(errorOf(j).find("scene.box: unknown field 'size'"), std::string::npos) << errorOf(j);
  j = minimalScene();
  j["stepz"] = 3;
  EXPECT_NE(errorOf(j).find("unknown field 'stepz'"), std::string::npos);
  j = minimalScene();
  j["box"]["boundaries"][0] = "sticky";
  EXPECT_NE(errorOf(j).find("scene.box.boundaries[0]"), std::string::npos);
  j = minimalScene();
  j["particles"][0]["material"] = "steel";
  EXPECT_NE(errorOf(j).find("no material named 'steel'"), std::string::npos);
  j = minimalScene();
  j["steps"] = -5;
  EXPECT_NE(errorOf(j).find("scene.steps"), std::string::npos);
  j = minimalScene();
  j["particles"][0]["position_m"] = {1, 2};
  EXPECT_NE(errorOf(j).find("scene.particles[0].position_m"), std::string::npos);
  j = minimalScene();
  j["model"] = {{"tensile_normal_force", "yes"}};
  EXPECT_NE(errorOf(j).find("scene.model.tensile_normal_force"), std::string::npos);
  j["model"] = {{"coulomb_cap", "spring!"}};
  EXPECT_NE(errorOf(j).find("scene.model.coulomb_cap: must be \"total\" or \"spring\""), std::string::npos);
  j["model"] = {{"frame_contact_radius", "sphere"}, {"rolling_guard", false}};
  const Scene switched = parseScene(j);
  EXPECT_EQ(switched.config.model.frame_contact_radius, contact::ModelSwitches::FrameContactRadius::Sphere);
  EXPECT_FALSE(switched.config.model.rolling_guard);
  EXPECT_TRUE(switched.config.model.frame_nodes);
  EXPECT_THROW(parseSceneText("{\"materials\": ["), InputError);
}

TEST(Scene, DefaultTimeStepWhenAbsent) {
  json j = minimalScene();
  j.erase("dt_s");
  const Scene s = parseScene(j);
  EXPECT_FALSE(s.dt_given);
  EXPECT_GT(s.config.dt_s, 0.0);
  EXPECT_LT(s.config.dt_s, 2.4e-6);
}

TEST(Scene, SchemaAndParserAcceptTheSameFields) {
  const json schema = json::parse(sceneSchemaText());
  // Walk the schema's objects along the same paths the parser names.
  auto propsOf = [&](const json& node) {
    std::set<std::string> keys;
    for (const auto& [k, v] : node.at("properties").items()) keys.insert(k);
    EXPECT_FALSE(node.value("additionalProperties", true)) << "schema object allows unknown fields";
    return keys;
  };
  const auto& fields = sceneFieldNames();
  const json& top = schema;
  EXPECT_EQ(propsOf(top), fields.at("scene"));
  EXPECT_EQ(propsOf(top["properties"]["materials"]["items"]), fields.at("scene.materials[]"));
  EXPECT_EQ(propsOf(top["properties"]["box"]), fields.at("scene.box"));
  EXPECT_EQ(propsOf(top["properties"]["walls"]["items"]), fields.at("scene.walls[]"));
  EXPECT_EQ(propsOf(top["properties"]["particles"]["items"]), fields.at("scene.particles[]"));
  EXPECT_EQ(propsOf(top["properties"]["insert"]), fields.at("scene.insert"));
  EXPECT_EQ(propsOf(top["properties"]["model"]), fields.at("scene.model"));
  EXPECT_EQ(propsOf(top["properties"]["output"]), fields.at("scene.output"));
  EXPECT_EQ(propsOf(top["properties"]["vtk"]), fields.at("scene.vtk"));
}

TEST(SceneRunner, WritesTrajectoryRowsAndVtk) {
  json j = minimalScene();
  j["output"] = {{"every", 50}, {"format", "jsonl"}};
  const auto dir = std::filesystem::temp_directory_path() / ("poreflow_scene_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);  // the runner makes the snapshots' folder (as the demo scene needs)
  j["vtk"] = {{"every", 100}, {"prefix", (dir / "vtk" / "frame").string()}};
  const Scene s = parseScene(j);
  std::ostringstream out;
  runScene(s, out);
  std::istringstream lines(out.str());
  std::string line;
  std::vector<json> rows;
  while (std::getline(lines, line)) rows.push_back(json::parse(line));
  ASSERT_EQ(rows.size(), 3u);  // steps 0, 50, 100
  EXPECT_EQ(rows[2]["step"], 100);
  // Free flight at -0.1 m/s for 1e-5 s (no gravity): z drops by 1 um exactly.
  EXPECT_NEAR(rows[2]["position_m"][2].get<double>(), 0.0002 - 1e-6, 1e-15);
  std::ifstream vtk(dir / "vtk" / "frame_0000000100.vtk");
  ASSERT_TRUE(vtk.good());
  std::string header;
  std::getline(vtk, header);
  EXPECT_EQ(header, "# vtk DataFile Version 3.0");
  std::stringstream body;
  body << vtk.rdbuf();
  EXPECT_NE(body.str().find("POINTS 1 double"), std::string::npos);
  EXPECT_NE(body.str().find("VECTORS omega double"), std::string::npos);
  std::filesystem::remove_all(dir);
}
