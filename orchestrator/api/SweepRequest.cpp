#include "orchestrator/api/SweepRequest.hpp"

#include <algorithm>
#include <map>

#include "engine/core/Error.hpp"
#include "engine/experiment/Experiment.hpp"
#include "engine/experiment/JsonSchema.hpp"

namespace poreflow::api {

using json = nlohmann::json;
using namespace poreflow::engine::experiment;

namespace {

/// An axis's list; a value listed twice (equal to the 12 significant digits a job spec keeps)
/// is refused by name, since it would be one point counted twice.
std::vector<double> axisValues(const json& grid, const char* axis) {
  std::vector<double> out;
  std::map<double, std::size_t> seen;
  for (const json& v : grid[axis]) {
    const double value = canonicalNumber(v.get<double>());
    const std::string at = std::string("grid.") + axis + "[" + std::to_string(out.size()) + "]";
    if (const auto [it, fresh] = seen.emplace(value, out.size()); !fresh)
      throw RequestError(400, at,
                         at + ": " + json(value).dump() + " is listed already, as grid." + axis + "[" +
                             std::to_string(it->second) + "] (values equal to 12 significant digits are one point)");
    out.push_back(v.get<double>());
  }
  return out;
}

/// The field a violation names: "grid.mu_s[2]: must be number" -> "grid.mu_s[2]".
std::string violationField(const std::string& violation) {
  const auto colon = violation.find(": ");
  return colon == std::string::npos ? std::string() : violation.substr(0, colon);
}

/// The field a job-spec error names: its message starts "job spec:\n  <field>: ...".
std::string specField(const std::string& message) {
  const auto start = message.find("\n  ");
  if (start == std::string::npos) return "base";
  const auto colon = message.find(':', start + 3);
  return "base." + message.substr(start + 3, colon == std::string::npos ? std::string::npos : colon - start - 3);
}

}  // namespace

queue::NewJob newJobOf(const JobSpec& spec, double planned_particle_steps) {
  queue::NewJob job;
  job.spec = spec.canonical;
  job.spec_hash = spec.hash;
  job.D_over_dp = spec.D_over_dp;
  job.mu_s = spec.mu_s;
  job.e = spec.e;
  job.Lx_mm = spec.canonical["Lx_mm"].get<double>();
  job.packing_seed = static_cast<std::int64_t>(spec.packing_seed);
  job.planned_particle_steps = planned_particle_steps;
  job.study_setup = spec.study_setup;
  job.study_setup_hash = spec.study_setup_hash;
  return job;
}

SweepRequest parseSweepRequest(const json& body) {
  if (!body.is_object()) throw RequestError(400, "", "the sweep must be a JSON object");
  static const json schema = json::parse(sweepSchemaText());
  if (const auto problems = schemaViolations(schema, body); !problems.empty()) {
    std::string message = problems.front();
    for (std::size_t k = 1; k < problems.size(); ++k) message += "; " + problems[k];
    throw RequestError(400, violationField(problems.front()), message);
  }
  const json filled = withDefaults(schema, body);
  const json base = filled.value("base", json::object());
  // Replicas write seeds.packing: a "seeds" that is no object is refused here, by name (the
  // job schema would say so too, but only after the write had failed on it).
  if (base.contains("seeds") && !base["seeds"].is_object())
    throw RequestError(400, "base.seeds", "base.seeds: must be an object {\"frame\", \"packing\"}");
  const json grid = filled.value("grid", json::object());

  SweepRequest out;
  out.dry_run = filled["dry_run"];
  const int replicas = filled["replicas"];
  out.submission.priority = filled["priority"];
  out.submission.name = filled["name"];

  // The grid's size first, so an absurd one is refused before any point is built.
  std::vector<std::pair<const char*, std::vector<double>>> axes;
  std::size_t count = static_cast<std::size_t>(replicas);
  for (const char* axis : engine::experiment::kStudyAxes)
    if (grid.contains(axis)) {
      axes.emplace_back(axis, axisValues(grid, axis));
      count *= axes.back().second.size();
      if (count > kMaxJobsPerSweep)
        throw RequestError(400, "grid",
                           "grid: more than " + std::to_string(kMaxJobsPerSweep) +
                               " jobs (the product of the lists times the replicas)");
    }
  // A packing seed that is no unsigned integer stays as given, so that the job spec's own check
  // refuses it by name (as `poreflow run` does) rather than a replica number replacing it.
  const bool seed_given = base.contains("seeds") && base["seeds"].contains("packing");
  const bool seed_usable = !seed_given || base["seeds"]["packing"].is_number_unsigned();
  const std::uint64_t seed0 = seed_given && seed_usable ? base["seeds"]["packing"].get<std::uint64_t>() : 1;
  std::vector<std::size_t> index(axes.size(), 0);
  for (std::size_t n = 0; n < count / static_cast<std::size_t>(replicas); ++n) {
    json point = base;
    for (std::size_t a = 0; a < axes.size(); ++a) point[axes[a].first] = axes[a].second[index[a]];
    for (int r = 0; r < replicas; ++r) {
      json spec_json = point;
      if (seed_usable) spec_json["seeds"]["packing"] = seed0 + static_cast<std::uint64_t>(r);
      JobSpec spec;
      JobPlan plan;
      try {
        spec = parseJobSpec(spec_json);
        plan = planJob(spec);
      } catch (const engine::InputError& e) {
        std::string where;
        for (std::size_t a = 0; a < axes.size(); ++a)
          where += std::string(a ? ", " : "") + axes[a].first + " = " + json(axes[a].second[index[a]]).dump();
        throw RequestError(400, specField(e.what()),
                           std::string(e.what()) + (where.empty() ? "" : "\n  (at the grid point " + where + ")"));
      }
      out.planned_particle_steps += plan.particle_steps;
      out.submission.jobs.push_back(newJobOf(spec, plan.particle_steps));
    }
    for (std::size_t a = axes.size(); a-- > 0;) {  // the next point: the last axis runs fastest
      if (++index[a] < axes[a].second.size()) break;
      index[a] = 0;
    }
  }
  json request = body;
  request.erase("dry_run");
  out.submission.request = request;
  return out;
}

}  // namespace poreflow::api
