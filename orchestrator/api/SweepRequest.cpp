#include "orchestrator/api/SweepRequest.hpp"

#include <algorithm>
#include <cmath>

#include "engine/core/Error.hpp"
#include "engine/experiment/Experiment.hpp"

namespace poreflow::api {

using json = nlohmann::json;
using namespace poreflow::engine::experiment;

namespace {

constexpr const char* kAxes[] = {"D_over_dp", "mu_s", "e", "Lx_mm"};

std::vector<double> axisValues(const json& grid, const char* axis) {
  const std::string field = std::string("grid.") + axis;
  const json& list = grid[axis];
  if (!list.is_array()) throw RequestError(400, field, field + ": must be a list of numbers");
  if (list.empty()) throw RequestError(400, field, field + ": must hold at least one value");
  if (list.size() > kMaxAxisValues)
    throw RequestError(400, field, field + ": " + std::to_string(list.size()) + " values, more than " +
                                       std::to_string(kMaxAxisValues));
  std::vector<double> out;
  for (std::size_t k = 0; k < list.size(); ++k) {
    if (!list[k].is_number() || !std::isfinite(list[k].get<double>()))
      throw RequestError(400, field + "[" + std::to_string(k) + "]",
                         field + "[" + std::to_string(k) + "]: must be a finite number");
    out.push_back(list[k].get<double>());
  }
  return out;
}

int integerField(const json& body, const char* key, int fallback, int lo, int hi) {
  if (!body.contains(key)) return fallback;
  const json& v = body[key];
  if (!v.is_number_integer() || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi)
    throw RequestError(400, key, std::string(key) + ": must be an integer in [" + std::to_string(lo) + ", " +
                                     std::to_string(hi) + "]");
  return static_cast<int>(v.get<std::int64_t>());
}

/// The field a job-spec error names: its message starts "job spec:\n  <field>: ...".
std::string specField(const std::string& message) {
  const auto start = message.find("\n  ");
  if (start == std::string::npos) return "base";
  const auto colon = message.find(':', start + 3);
  return "base." + message.substr(start + 3, colon == std::string::npos ? std::string::npos : colon - start - 3);
}

}  // namespace

SweepRequest parseSweepRequest(const json& body) {
  if (!body.is_object()) throw RequestError(400, "", "the sweep must be a JSON object");
  for (const auto& [key, v] : body.items())
    if (key != "name" && key != "base" && key != "grid" && key != "replicas" && key != "priority" && key != "dry_run")
      throw RequestError(400, key, key + ": unknown field (name, base, grid, replicas, priority, dry_run)");
  if (!body.contains("name") || !body["name"].is_string() || body["name"].get<std::string>().empty() ||
      body["name"].get<std::string>().size() > 200)
    throw RequestError(400, "name", "name: must be a string of 1 to 200 characters");
  const json base = body.value("base", json::object());
  if (!base.is_object()) throw RequestError(400, "base", "base: must be an object of job spec fields");
  const json grid = body.value("grid", json::object());
  if (!grid.is_object()) throw RequestError(400, "grid", "grid: must be an object of lists");
  for (const auto& [key, v] : grid.items())
    if (std::find(std::begin(kAxes), std::end(kAxes), key) == std::end(kAxes))
      throw RequestError(400, "grid." + key, "grid." + key + ": unknown axis (D_over_dp, mu_s, e, Lx_mm)");
  if (body.contains("dry_run") && !body["dry_run"].is_boolean())
    throw RequestError(400, "dry_run", "dry_run: must be true or false");

  SweepRequest out;
  out.dry_run = body.value("dry_run", false);
  const int replicas = integerField(body, "replicas", 1, 1, kMaxReplicas);
  out.submission.priority = integerField(body, "priority", 0, -1000, 1000);
  out.submission.name = body["name"];

  // The grid's size first, so an absurd one is refused before any point is built.
  std::vector<std::pair<const char*, std::vector<double>>> axes;
  std::size_t count = static_cast<std::size_t>(replicas);
  for (const char* axis : kAxes)
    if (grid.contains(axis)) {
      axes.emplace_back(axis, axisValues(grid, axis));
      count *= axes.back().second.size();
      if (count > kMaxJobsPerSweep)
        throw RequestError(400, "grid", "grid: more than " + std::to_string(kMaxJobsPerSweep) +
                                            " jobs (the product of the lists times the replicas)");
    }
  const std::uint64_t seed0 = base.contains("seeds") && base["seeds"].is_object() && base["seeds"].contains("packing") &&
                                      base["seeds"]["packing"].is_number_unsigned()
                                  ? base["seeds"]["packing"].get<std::uint64_t>()
                                  : 1;
  std::vector<std::size_t> index(axes.size(), 0);
  for (std::size_t n = 0; n < count / static_cast<std::size_t>(replicas); ++n) {
    json point = base;
    for (std::size_t a = 0; a < axes.size(); ++a) point[axes[a].first] = axes[a].second[index[a]];
    for (int r = 0; r < replicas; ++r) {
      json spec_json = point;
      spec_json["seeds"]["packing"] = seed0 + static_cast<std::uint64_t>(r);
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
      queue::NewJob job;
      job.spec = spec.canonical;
      job.spec_hash = spec.hash;
      job.D_over_dp = spec.D_over_dp;
      job.mu_s = spec.mu_s;
      job.e = spec.e;
      job.Lx_mm = spec.canonical["Lx_mm"].get<double>();
      job.packing_seed = static_cast<std::int64_t>(spec.packing_seed);
      job.planned_particle_steps = plan.particle_steps;
      out.planned_particle_steps += plan.particle_steps;
      out.submission.jobs.push_back(std::move(job));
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
