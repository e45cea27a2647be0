#include "engine/experiment/JobSpec.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "engine/core/Error.hpp"
#include "engine/core/Fnv1a.hpp"
#include "engine/experiment/JsonSchema.hpp"
#include "engine/io/ModelSwitchesJson.hpp"

namespace poreflow::engine::experiment {

using json = nlohmann::json;

std::string fnv1a64Hex(std::string_view text) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(text)));
  return buf;
}

double canonicalNumber(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.12g", v);
  return std::strtod(text, nullptr);
}

JobSpec parseJobSpec(const json& spec) {
  static const json schema = json::parse(jobSchemaText());
  if (!spec.is_object()) throw InputError("job spec: must be a JSON object");
  std::vector<std::string> problems = schemaViolations(schema, spec);
  json c = withDefaults(schema, spec);
  if (problems.empty()) {
    if (!c.contains("Ly_mm")) c["Ly_mm"] = 0.5 * c["Lx_mm"].get<double>();
    if (c["geometry"] == "orifice" && c["Do_over_dp"].get<double>() / c["D_over_dp"].get<double>() * 1.2 >
                                          std::min(c["Lx_mm"].get<double>(), c["Ly_mm"].get<double>()))
      problems.push_back("Do_over_dp: the hole (D_o = Do_over_dp dp, dp = 1.2 mm / D_over_dp) must fit in the box");
    // The plate carries the exited spheres down with it (they hold the column): its whole path
    // lies in the box, which must stay a reasonable size.
    if (c["U0_m_per_s"].is_number() && c["U0_m_per_s"].get<double>() * c["window"]["t_max_s"].get<double>() > 0.05)
      problems.push_back("U0_m_per_s: the plate would travel U0 x window.t_max_s = " +
                         std::to_string(1e3 * c["U0_m_per_s"].get<double>() * c["window"]["t_max_s"].get<double>()) +
                         " mm, more than 50 mm: shorten the window, or use \"open\" above U0_max");
    if (c["geometry"] == "frame" && spec.contains("Do_over_dp"))
      problems.push_back("Do_over_dp: only for geometry \"orifice\"");
  }
  if (!problems.empty()) {
    std::string msg = "job spec:";
    for (const auto& p : problems) msg += "\n  " + p;
    throw InputError(msg);
  }
  if (c["geometry"] == "frame") c.erase("Do_over_dp");
  // One spelling per value: 6 and 6.0 are the same width, so every "number" field is stored as
  // a double (the "integer" ones, seeds and target_clogs, stay integers), rounded to 12
  // significant digits, so that 0.3 and 0.1 + 0.2 (0.30000000000000004) are one point.
  auto asDouble = [](json& v) {
    if (v.is_number()) v = canonicalNumber(v.get<double>());
  };
  for (auto& [key, v] : c.items())
    if (key != "seeds" && key != "window") asDouble(v);
  for (auto& [key, v] : c["window"].items())
    if (key != "target_clogs") asDouble(v);
  JobSpec s;
  s.D_over_dp = c["D_over_dp"];
  s.mu_s = c["mu_s"];
  s.e = c["e"];
  s.mu_r = c["mu_r"];
  s.Lx_m = 1e-3 * c["Lx_mm"].get<double>();
  s.Ly_m = 1e-3 * c["Ly_mm"].get<double>();
  s.Lz_m = 1e-3 * c["Lz_mm"].get<double>();
  s.spacing_m = 1e-3 * c["spacing_mm"].get<double>();
  s.strut_section_m2 = 1e-6 * c["strut_section_mm2"].get<double>();
  s.strut_taper = c["strut_taper"];
  s.E_Pa = c["E_Pa"];
  s.nu = c["nu"];
  s.rho_p_kg_m3 = c["rho_p_kg_m3"];
  s.bed_height_m = 1e-3 * c["bed_height_mm"].get<double>();
  if (c["U0_m_per_s"].is_number()) s.U0_m_per_s = c["U0_m_per_s"].get<double>();
  s.reinsert = c["reinsert"];
  s.geometry = c["geometry"] == "orifice" ? Geometry::Orifice : Geometry::Frame;
  if (s.geometry == Geometry::Orifice) s.Do_over_dp = c["Do_over_dp"];
  if (c["t_c_s"].is_number()) s.t_c_s = c["t_c_s"].get<double>();
  const json& w = c["window"];
  s.t_max_s = w["t_max_s"];
  s.target_clogs = w["target_clogs"].get<std::uint64_t>();
  s.arrest_s = w["arrest_s"];
  s.arrest_ke_ratio = w["arrest_ke_ratio"];
  s.frame_seed = c["seeds"]["frame"].get<std::uint64_t>();
  s.packing_seed = c["seeds"]["packing"].get<std::uint64_t>();
  s.dt_fraction = c["dt_fraction"];
  s.fill = c["fill"] == "rounds" ? FillMethod::Rounds : FillMethod::Growth;
  s.model = io::modelSwitchesFrom(c["model"], "model");
  // The paper's law and protocol are no fields at all: the points stored before the switches
  // existed keep their hashes.
  if (s.model == contact::ModelSwitches{}) c.erase("model");
  if (s.reinsert) c.erase("reinsert");
  // The points stored while the rounds were the default were hashed without "fill": the hashes
  // still leave "rounds" out, while the documents name it (an absent fill now means growth).
  auto hashOf = [rounds = s.fill == FillMethod::Rounds](json j) {
    if (rounds) j.erase("fill");
    return fnv1a64Hex(j.dump());
  };
  s.canonical = c;
  s.hash = hashOf(c);
  json setup = c;
  setup.erase("window");
  s.setup_hash = hashOf(setup);
  json fill = setup;
  for (const char* after_release : {"U0_m_per_s", "model", "t_c_s", "reinsert"}) fill.erase(after_release);
  // The travel as the box is computed from it (JobSetup.cpp), printed to the last bit.
  if (s.U0_m_per_s) fill["plate_travel_m"] = *s.U0_m_per_s * s.t_max_s;
  s.fill_hash = hashOf(fill);
  s.fill_inputs = std::move(fill);
  s.study_setup = studySetupOf(c);
  s.study_setup_hash = hashOf(s.study_setup);
  return s;
}

bool isStudyAxis(std::string_view name) {
  return std::find(std::begin(kStudyAxes), std::end(kStudyAxes), name) != std::end(kStudyAxes);
}

std::optional<double> studyAxisDefault(std::string_view axis) {
  static const json schema = json::parse(jobSchemaText());
  const json& p = schema.at("properties").at(std::string(axis));
  if (!p.contains("default")) return std::nullopt;
  return p["default"].get<double>();
}

json studySetupOf(const json& canonical) {
  json setup = canonical;
  for (const char* axis : kStudyAxes) setup.erase(axis);
  setup.erase("seeds");
  // The paper's box is as deep as half its width at every width: the ratio is the setup.
  setup.erase("Ly_mm");
  setup["Ly_over_Lx"] = canonicalNumber(canonical.at("Ly_mm").get<double>() / canonical.at("Lx_mm").get<double>());
  return setup;
}

namespace {
const JobSpec& paperSpec() {
  static const JobSpec paper = parseJobSpec({{"D_over_dp", 4.0}});
  return paper;
}
}  // namespace

const json& paperStudySetup() { return paperSpec().study_setup; }
const std::string& paperStudySetupHash() { return paperSpec().study_setup_hash; }

std::vector<std::string> specDifferences(const json& a, const json& b) {
  std::vector<std::string> out;
  auto walk = [&](auto&& self, const json& x, const json& y, const std::string& at) -> void {
    if (x.is_object() && y.is_object()) {
      json keys = json::object();
      for (const auto& [k, v] : x.items()) keys[k] = true;
      for (const auto& [k, v] : y.items()) keys[k] = true;
      for (const auto& [k, v] : keys.items())
        self(self, x.value(k, json()), y.value(k, json()), at.empty() ? k : at + "." + k);
    } else if (x != y) {
      out.push_back(at);
    }
  };
  walk(walk, a, b, "");
  return out;
}

}  // namespace poreflow::engine::experiment
