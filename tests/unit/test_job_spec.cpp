// The job spec (engine/experiment/JobSpec.hpp) against schema/job.schema.json, its canonical
// form and hash; the schema subset validator (JsonSchema.hpp) on its own.
#include <gtest/gtest.h>

#include <algorithm>

#include <nlohmann/json.hpp>

#include "engine/core/Error.hpp"
#include "engine/experiment/JobSpec.hpp"
#include "engine/experiment/JsonSchema.hpp"

using namespace poreflow::engine;
using namespace poreflow::engine::experiment;
using json = nlohmann::json;

namespace {

/// The InputError message of parsing `spec`, or "" when it parses.
std::string errorOf(const json& spec) {
  try {
    parseJobSpec(spec);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(JobSpec, DefaultsAreThePapers) {
  const JobSpec s = parseJobSpec({{"D_over_dp", 4.0}});
  EXPECT_EQ(s.D_over_dp, 4.0);
  EXPECT_EQ(s.mu_s, 0.3);
  EXPECT_EQ(s.e, 0.6);
  EXPECT_EQ(s.mu_r, 0.3);
  EXPECT_DOUBLE_EQ(s.Lx_m, 6e-3);
  EXPECT_DOUBLE_EQ(s.Ly_m, 3e-3);  // Lx / 2
  EXPECT_DOUBLE_EQ(s.Lz_m, 20e-3);
  EXPECT_DOUBLE_EQ(s.strut_section_m2, 0.0104e-6);
  EXPECT_EQ(s.E_Pa, 1e7);
  EXPECT_EQ(s.rho_p_kg_m3, 2000.0);
  EXPECT_FALSE(s.U0_m_per_s.has_value());  // "open"
  EXPECT_FALSE(s.t_c_s.has_value());       // "auto"
  EXPECT_EQ(s.geometry, Geometry::Frame);
  EXPECT_EQ(s.canonical["Ly_mm"], 3.0);
  EXPECT_EQ(s.canonical["window"]["t_max_s"], 2.0);
  EXPECT_FALSE(s.canonical.contains("Do_over_dp"));  // only for the orifice
  const JobSpec wide = parseJobSpec({{"D_over_dp", 4.0}, {"Lx_mm", 12}});
  EXPECT_DOUBLE_EQ(wide.Ly_m, 6e-3);
  const JobSpec plate = parseJobSpec({{"D_over_dp", 4.0},
                                      {"U0_m_per_s", 0.05},
                                      {"t_c_s", 0.01},
                                      {"geometry", "orifice"},
                                      {"Do_over_dp", 4.5},
                                      {"window", {{"t_max_s", 0.5}}}});
  EXPECT_EQ(*plate.U0_m_per_s, 0.05);
  EXPECT_EQ(*plate.t_c_s, 0.01);
  EXPECT_EQ(plate.Do_over_dp, 4.5);
}

// The study setup (what replicas share, issue 23): everything but the four axes and the seeds,
// the box's depth as its ratio to the width, so that a sweep over Lx at the paper's Ly = Lx / 2
// is one setup.
TEST(JobSpec, AStudySetupIsTheSpecWithoutItsAxesAndSeeds) {
  const auto setup = [](const char* text) { return parseJobSpec(json::parse(text)).study_setup_hash; };
  const std::string paper = setup(R"({"D_over_dp": 4})");
  EXPECT_EQ(setup(R"({"D_over_dp": 5.6, "mu_s": 0.2, "e": 0.9, "Lx_mm": 8, "seeds": {"packing": 7, "frame": 3}})"),
            paper);
  EXPECT_EQ(setup(R"({"D_over_dp": 4, "Lx_mm": 8, "Ly_mm": 4})"), paper);
  EXPECT_NE(setup(R"({"D_over_dp": 4, "Lx_mm": 8, "Ly_mm": 3})"), paper);
  for (const char* other :
       {R"({"D_over_dp": 4, "Lz_mm": 5})", R"({"D_over_dp": 4, "bed_height_mm": 10})",
        R"({"D_over_dp": 4, "mu_r": 0.1})", R"({"D_over_dp": 4, "strut_section_mm2": 0.02})",
        R"({"D_over_dp": 4, "U0_m_per_s": 0.01})", R"({"D_over_dp": 4, "window": {"t_max_s": 3}})",
        R"({"D_over_dp": 4, "reinsert": false})", R"({"D_over_dp": 4, "model": {"rolling_guard": false}})",
        R"({"D_over_dp": 4, "geometry": "orifice"})"})
    EXPECT_NE(setup(other), paper) << other;
  EXPECT_EQ(fnv1a64Hex(paperStudySetup().dump()), paper);
  EXPECT_FALSE(paperStudySetup().contains("D_over_dp"));
  EXPECT_EQ(paperStudySetup()["Ly_over_Lx"], 0.5);
  EXPECT_EQ(studyAxisDefault("mu_s"), 0.3);
  EXPECT_EQ(studyAxisDefault("Lx_mm"), 6.0);
  EXPECT_EQ(studyAxisDefault("D_over_dp"), std::nullopt);
}

TEST(JobSpec, TheSamePointHasTheSameHash) {
  const JobSpec a = parseJobSpec(json::parse(R"({"D_over_dp": 4, "mu_s": 0.3, "Lx_mm": 6})"));
  const JobSpec b = parseJobSpec(json::parse(R"({"Lx_mm": 6.0, "D_over_dp": 4.0})"));  // defaults, order, 6 vs 6.0
  const JobSpec c = parseJobSpec(json::parse(R"({"D_over_dp": 4, "window": {"t_max_s": 5}})"));
  const JobSpec d = parseJobSpec(json::parse(R"({"D_over_dp": 4.25})"));
  const JobSpec e = parseJobSpec(json::parse(R"({"D_over_dp": 4, "seeds": {"packing": 2}})"));
  EXPECT_EQ(a.canonical.dump(), b.canonical.dump());
  EXPECT_EQ(a.hash, b.hash);
  // Another window is another point, of the same setup (the run of one can extend into the other).
  EXPECT_NE(a.hash, c.hash);
  EXPECT_EQ(a.setup_hash, c.setup_hash);
  EXPECT_EQ(specDifferences(a.canonical, c.canonical), std::vector<std::string>{"window.t_max_s"});
  EXPECT_NE(a.setup_hash, d.setup_hash);
  EXPECT_NE(a.hash, d.hash);
  EXPECT_NE(a.hash, e.hash);
  EXPECT_EQ(a.hash.size(), 16u);
  // The canonical form parses back to the same spec.
  EXPECT_EQ(parseJobSpec(a.canonical).hash, a.hash);
  // Floats are rounded to 12 significant digits before hashing: 0.1 + 0.2 is the point 0.3.
  json sum = json::parse(R"({"D_over_dp": 4, "Lx_mm": 6})");
  sum["mu_s"] = 0.1 + 0.2;
  ASSERT_NE(0.1 + 0.2, 0.3);
  EXPECT_EQ(parseJobSpec(sum).hash, a.hash);
  EXPECT_EQ(parseJobSpec(sum).mu_s, 0.3);
  sum["mu_s"] = 0.3000001;  // a difference a user means stays one
  EXPECT_NE(parseJobSpec(sum).hash, a.hash);
  // FNV-1a 64 reference values (from the algorithm's published test vectors).
  EXPECT_EQ(fnv1a64Hex(""), "cbf29ce484222325");
  EXPECT_EQ(fnv1a64Hex("a"), "af63dc4c8601ec8c");
}

TEST(JobSpec, BadSpecsNameTheField) {
  EXPECT_NE(errorOf(json::array()).find("must be a JSON object"), std::string::npos);
  EXPECT_NE(errorOf(json::object()).find("D_over_dp: is required"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", -1}}).find("D_over_dp: must be >= 1.5"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", "four"}}).find("D_over_dp: must be number"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"mu_k", 0.2}}).find("mu_k: unknown field"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"window", {{"t_max_s", -1}}}}).find("window.t_max_s: must be > 0"),
            std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"window", {{"tmax", 1}}}}).find("window.tmax: unknown field"),
            std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"U0_m_per_s", "fast"}}).find("U0_m_per_s: must be one of"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"U0_m_per_s", 0}}).find("U0_m_per_s"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"t_c_s", -0.1}}).find("t_c_s"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"e", 1.5}}).find("e: must be <= 1"), std::string::npos);
  EXPECT_NE(
      errorOf({{"D_over_dp", 4}, {"window", {{"target_clogs", 1.5}}}}).find("window.target_clogs: must be integer"),
      std::string::npos);
  // Run options are not the job's: the spec refuses them.
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"threads", 2}}).find("threads"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"seeds", {{"frame", -3}}}}).find("seeds.frame: must be >= 0"),
            std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"geometry", "sieve"}}).find("geometry: must be one of"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"Do_over_dp", 5}}).find("Do_over_dp: only for geometry"), std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 2}, {"geometry", "orifice"}, {"Do_over_dp", 20}}).find("must fit in the box"),
            std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"U0_m_per_s", 0.05}}).find("more than 50 mm"), std::string::npos);
  // Several problems are all listed.
  const std::string many = errorOf({{"D_over_dp", 0}, {"mu_s", -1}});
  EXPECT_NE(many.find("D_over_dp"), std::string::npos);
  EXPECT_NE(many.find("mu_s"), std::string::npos);
}

// The contact-law switches (docs/engine.md): the paper's law is no field, so that the points
// stored before the switches existed keep their hashes; any other setting is another point and
// another setup, named in the differences.
TEST(JobSpec, ModelSwitchesAreOptionalAndOnlyANonDefaultOneChangesThePoint) {
  const JobSpec plain = parseJobSpec({{"D_over_dp", 4.0}});
  const JobSpec spelled =
      parseJobSpec({{"D_over_dp", 4.0}, {"model", {{"coulomb_cap", "total"}, {"frame_nodes", true}}}});
  const JobSpec liggghts =
      parseJobSpec({{"D_over_dp", 4.0}, {"model", {{"rolling_normal_force", "elastic"}, {"rolling_guard", false}}}});
  EXPECT_FALSE(plain.canonical.contains("model"));
  EXPECT_EQ(plain.model, contact::ModelSwitches{});
  EXPECT_EQ(spelled.hash, plain.hash);
  EXPECT_NE(liggghts.setup_hash, plain.setup_hash);
  EXPECT_EQ(liggghts.model.rolling_normal_force, contact::ModelSwitches::RollingNormalForce::Elastic);
  EXPECT_FALSE(liggghts.model.rolling_guard);
  EXPECT_TRUE(liggghts.model.rolling_resists_twist);  // the rest keep the paper's
  EXPECT_EQ(liggghts.canonical["model"]["rolling_resists_twist"], true);
  EXPECT_EQ(parseJobSpec(liggghts.canonical).hash, liggghts.hash);
  const auto diff = specDifferences(plain.canonical, liggghts.canonical);
  EXPECT_NE(std::find(diff.begin(), diff.end(), "model"), diff.end());
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"model", {{"coulomb_cap", "both"}}}}).find("model.coulomb_cap: must be one of"),
            std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"model", {{"guard", false}}}}).find("model.guard: unknown field"),
            std::string::npos);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"model", {{"frame_nodes", 1}}}}).find("model.frame_nodes: must be boolean"),
            std::string::npos);
}

// The paper's protocol re-inserts the removed spheres on top; `reinsert: false` lets the bed drain
// (as LIGGGHTS's runs without insertion do). Like the switches, the default is no field.
TEST(JobSpec, ReinsertIsOptionalAndOnlyDrainingChangesThePoint) {
  const JobSpec plain = parseJobSpec({{"D_over_dp", 4.0}});
  const JobSpec spelled = parseJobSpec({{"D_over_dp", 4.0}, {"reinsert", true}});
  const JobSpec drain = parseJobSpec({{"D_over_dp", 4.0}, {"reinsert", false}});
  EXPECT_TRUE(plain.reinsert);
  EXPECT_FALSE(plain.canonical.contains("reinsert"));
  EXPECT_EQ(spelled.hash, plain.hash);
  EXPECT_FALSE(drain.reinsert);
  EXPECT_NE(drain.hash, plain.hash);
  EXPECT_NE(drain.setup_hash, plain.setup_hash);
  EXPECT_EQ(parseJobSpec(drain.canonical).hash, drain.hash);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"reinsert", "no"}}).find("reinsert: must be boolean"), std::string::npos);
}

// The fill is part of the point: growth (the default) and rounds are two setups, never pooled
// in one diagram. Rounds were the default before, left out of the canonical spec, so the hashes
// still leave "fill": "rounds" out and every point stored then keeps its hash (4bb423671b8fb052
// is the one commit 353bcee gave {"D_over_dp": 3.5}); the canonical spec names it, so that a
// stored rounds point never reads back as growth. 16892adc7b12e24d is the setup hash
// {"D_over_dp": 5.6, "fill": "growth"} had at commit 2a66a93 (docs/validation/paper-point-5.6).
TEST(JobSpec, TheFillIsPartOfThePointAndRoundsKeepsTheOldHashes) {
  const JobSpec growth = parseJobSpec({{"D_over_dp", 3.5}});
  const JobSpec spelled = parseJobSpec({{"D_over_dp", 3.5}, {"fill", "growth"}});
  const JobSpec rounds = parseJobSpec({{"D_over_dp", 3.5}, {"fill", "rounds"}});
  EXPECT_EQ(rounds.fill, FillMethod::Rounds);
  EXPECT_EQ(growth.fill, FillMethod::Growth);
  EXPECT_EQ(rounds.canonical.at("fill"), "rounds");
  EXPECT_EQ(rounds.study_setup.at("fill"), "rounds");
  EXPECT_EQ(growth.canonical.at("fill"), "growth");
  EXPECT_EQ(rounds.hash, "4bb423671b8fb052");
  EXPECT_EQ(parseJobSpec(rounds.canonical).hash, rounds.hash);
  EXPECT_EQ(parseJobSpec(rounds.canonical).fill, FillMethod::Rounds);
  EXPECT_EQ(spelled.hash, growth.hash);
  EXPECT_EQ(parseJobSpec({{"D_over_dp", 5.6}}).setup_hash, "16892adc7b12e24d");
  EXPECT_NE(growth.hash, rounds.hash);
  EXPECT_NE(growth.setup_hash, rounds.setup_hash);
  EXPECT_NE(growth.fill_hash, rounds.fill_hash);
  EXPECT_NE(growth.study_setup_hash, rounds.study_setup_hash);
  EXPECT_EQ(parseJobSpec(growth.canonical).hash, growth.hash);
  EXPECT_NE(errorOf({{"D_over_dp", 4}, {"fill", "pour"}}).find("fill"), std::string::npos);
}

// The fill hash names what the bed's fill and settling depend on: what acts only from the release
// (the window, the model switches, t_c_s, reinsert) leaves it alone, and so do U0 and the window
// of a plate-controlled job as long as the plate travels as far (the box's depth). Everything
// the fill reads (the frame, the material, dp, the bed, the packing seed, the method) changes it.
TEST(JobSpec, TheFillHashIsTheFillsInputsAlone) {
  const auto fill = [](const char* text) { return parseJobSpec(json::parse(text)).fill_hash; };
  const std::string plain = fill(R"({"D_over_dp": 4})");
  EXPECT_EQ(plain.size(), 16u);
  for (const char* same :
       {R"({"D_over_dp": 4, "window": {"t_max_s": 9, "target_clogs": 50, "arrest_s": 1}})",
        R"({"D_over_dp": 4, "model": {"rolling_guard": false}})", R"({"D_over_dp": 4, "t_c_s": 0.02})",
        R"({"D_over_dp": 4, "reinsert": false})", R"({"D_over_dp": 4, "seeds": {"frame": 1, "packing": 1}})"})
    EXPECT_EQ(fill(same), plain) << same;
  for (const char* other :
       {R"({"D_over_dp": 4.5})", R"({"D_over_dp": 4, "mu_s": 0.5})", R"({"D_over_dp": 4, "e": 0.9})",
        R"({"D_over_dp": 4, "Lx_mm": 8})", R"({"D_over_dp": 4, "bed_height_mm": 10})",
        R"({"D_over_dp": 4, "seeds": {"frame": 1, "packing": 2}})",
        R"({"D_over_dp": 4, "seeds": {"frame": 2, "packing": 1}})", R"({"D_over_dp": 4, "fill": "rounds"})",
        R"({"D_over_dp": 4, "dt_fraction": 0.1})", R"({"D_over_dp": 4, "U0_m_per_s": 0.01})"})
    EXPECT_NE(fill(other), plain) << other;
  // With a plate: 0.01 m/s for 2 s and 0.02 m/s for 1 s travel 0.02 m both, 0.01 m/s for 1 s does not.
  const std::string slow = fill(R"({"D_over_dp": 4, "U0_m_per_s": 0.01, "window": {"t_max_s": 2}})");
  EXPECT_EQ(fill(R"({"D_over_dp": 4, "U0_m_per_s": 0.02, "window": {"t_max_s": 1}})"), slow);
  EXPECT_NE(fill(R"({"D_over_dp": 4, "U0_m_per_s": 0.01, "window": {"t_max_s": 1}})"), slow);
}

TEST(JsonSchema, TheSubsetItChecks) {
  const json schema = json::parse(R"({
    "type": "object", "additionalProperties": false, "required": ["n"],
    "properties": {
      "n": {"type": "integer", "minimum": 1, "exclusiveMaximum": 10},
      "x": {"type": ["number", "null"]},
      "v": {"type": "array", "minItems": 2, "maxItems": 2, "items": {"type": "number", "exclusiveMinimum": 0}},
      "k": {"enum": ["a", "b"]},
      "u": {"oneOf": [{"type": "number"}, {"const": "open"}]},
      "o": {"type": "object", "properties": {"d": {"type": "number", "default": 7}}}
    }})");
  EXPECT_TRUE(
      schemaViolations(schema, json::parse(R"({"n": 3, "x": null, "v": [1, 2], "k": "a", "u": "open"})")).empty());
  EXPECT_TRUE(schemaViolations(schema, json::parse(R"({"n": 3.0, "u": 2.5})")).empty());  // 3.0 is an integer
  auto first = [&](const char* text) {
    const auto v = schemaViolations(schema, json::parse(text));
    return v.empty() ? std::string() : v.front();
  };
  EXPECT_EQ(first(R"({})"), "n: is required");
  EXPECT_EQ(first(R"({"n": 3.5})"), "n: must be integer (got 3.5)");
  EXPECT_EQ(first(R"({"n": 0})"), "n: must be >= 1 (got 0)");
  EXPECT_EQ(first(R"({"n": 10})"), "n: must be < 10 (got 10)");
  EXPECT_EQ(first(R"({"n": 1, "x": "s"})"), "x: must be number or null (got \"s\")");
  EXPECT_EQ(first(R"({"n": 1, "v": [1]})"), "v: needs at least 2 items (got 1)");
  EXPECT_EQ(first(R"({"n": 1, "v": [1, 0]})"), "v[1]: must be > 0 (got 0)");
  EXPECT_EQ(first(R"({"n": 1, "k": "c"})"), "k: must be one of [\"a\",\"b\"] (got \"c\")");
  EXPECT_NE(first(R"({"n": 1, "u": "shut"})").find("u: must be one of"), std::string::npos);
  EXPECT_NE(first(R"({"n": 1, "w": 1})").find("w: unknown field"), std::string::npos);
  // Defaults fill missing fields, nested objects included.
  const json filled = withDefaults(schema, json::parse(R"({"n": 2})"));
  EXPECT_EQ(filled["o"]["d"], 7);
  EXPECT_EQ(withDefaults(schema, json::parse(R"({"n": 2, "o": {"d": 1}})"))["o"]["d"], 1);
}

TEST(JsonSchema, TheCompiledSchemasAreTheCommittedOnes) {
  EXPECT_NO_THROW(json::parse(jobSchemaText()));
  EXPECT_NO_THROW(json::parse(resultSchemaText()));
  EXPECT_EQ(json::parse(jobSchemaText())["$id"], "poreflow/job.schema.json");
  EXPECT_EQ(json::parse(resultSchemaText())["$id"], "poreflow/result.schema.json");
}
