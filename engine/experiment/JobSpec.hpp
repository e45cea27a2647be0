#pragma once
/// @file JobSpec.hpp
/// A job: one point of a study, as schema/job.schema.json defines it (the schema is compiled in
/// and is the one place the fields, their limits and defaults live). parseJobSpec checks a spec
/// against it, fills the defaults, and gives the canonical form and its hash, so that two specs
/// for the same point are recognised as one.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/contact/ModelSwitches.hpp"

namespace poreflow::engine::experiment {

const std::string& jobSchemaText();
const std::string& resultSchemaText();

enum class Geometry { Frame, Orifice };
/// How the bed is made before the settling (docs/experiment.md, step 2).
enum class FillMethod { Growth, Rounds };

/// The spec's fields, SI units (converted from the _mm fields).
struct JobSpec {
  double D_over_dp = 0.0;
  double mu_s = 0.3, e = 0.6, mu_r = 0.3;
  double Lx_m = 6e-3, Ly_m = 3e-3, Lz_m = 20e-3;
  double spacing_m = 1e-3;
  double strut_section_m2 = 0.0104e-6;
  double strut_taper = 0.6;
  double E_Pa = 1e7, nu = 0.3, rho_p_kg_m3 = 2000.0;
  double bed_height_m = 20e-3;
  std::optional<double> U0_m_per_s;  ///< nullopt: "open"
  bool reinsert = true;              ///< removed spheres go back on top; false: the bed drains
  Geometry geometry = Geometry::Frame;
  double Do_over_dp = 5.0;
  std::optional<double> t_c_s;  ///< nullopt: automatic
  double t_max_s = 2.0;
  std::uint64_t target_clogs = 0;
  double arrest_s = 0.5, arrest_ke_ratio = 1e-6;
  std::uint64_t frame_seed = 1, packing_seed = 1;
  double dt_fraction = 0.2;
  FillMethod fill = FillMethod::Growth;
  /// The contact-law switches, from the release on (the paper's law by default).
  contact::ModelSwitches model;

  /// Every field, defaults filled, keys ordered (nlohmann's objects are sorted): dump() of it is
  /// the canonical text. `model` is left out when it is the paper's law, `reinsert` when true
  /// (so the points stored before these fields keep their hashes). `fill` is always named.
  nlohmann::json canonical;
  /// FNV-1a 64 of the canonical text, as 16 hex digits: the point's identity. Every hash below
  /// leaves out `"fill": "rounds"`, the default before the growth (its points keep their hashes).
  std::string hash;
  /// The same without the window: two specs with one setup hash build the same frame and bed
  /// and flow the same way, so a run of one can be extended into the other.
  std::string setup_hash;
  /// The fill's inputs alone: the setup without what acts only from the release on (U0, the
  /// model switches, t_c_s, reinsert), and with the plate's travel U0 t_max_s (to the bit) where there is a
  /// plate speed (the box's depth, hence the neighbour grid, follows it). Jobs with one fill
  /// hash settle to the same state bit for bit, so one settled fill serves them all.
  std::string fill_hash;
  nlohmann::json fill_inputs;  ///< what fill_hash hashes (a kept fill is matched on it, not on the hash alone)
  /// The study's setup: the canonical spec without the four axes and the seeds, Ly as Ly/Lx.
  /// Jobs with one study setup are replicas where their axes agree, and one phase diagram
  /// pools only them (docs/service.md, Setups).
  nlohmann::json study_setup;
  std::string study_setup_hash;  ///< FNV-1a 64 of study_setup's text
};

/// The axes of a study, as the jobs table and the API name them, in this order.
inline constexpr const char* kStudyAxes[] = {"D_over_dp", "mu_s", "e", "Lx_mm"};
bool isStudyAxis(std::string_view name);
/// The job schema's default of an axis (nullopt for D_over_dp, which has none).
std::optional<double> studyAxisDefault(std::string_view axis);

/// A number as the canonical spec spells it: rounded to 12 significant digits, so that 0.3 and
/// 0.1 + 0.2 are one value.
double canonicalNumber(double v);

/// The study setup of a canonical spec (JobSpec::study_setup), for specs stored before it was.
nlohmann::json studySetupOf(const nlohmann::json& canonical);
/// The paper's protocol: the study setup of a spec that gives nothing but the axes, and its hash.
const nlohmann::json& paperStudySetup();
const std::string& paperStudySetupHash();

/// Checks `spec` against the job schema and the rules a schema cannot say (Ly defaults to
/// Lx / 2; the orifice fits the box). Throws InputError listing what is wrong, each item named
/// by its field path ("window.t_max_s: must be > 0 (got -1)").
JobSpec parseJobSpec(const nlohmann::json& spec);

/// The fields in which two canonical specs differ, as paths ("mu_s", "window.t_max_s").
std::vector<std::string> specDifferences(const nlohmann::json& a, const nlohmann::json& b);

/// FNV-1a 64 (engine/core/Fnv1a.hpp) of `text` as 16 lower-case hex digits.
std::string fnv1a64Hex(std::string_view text);

}  // namespace poreflow::engine::experiment
