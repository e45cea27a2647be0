#pragma once
/// @file SweepRequest.hpp
/// A sweep as POST /api/v1/sweeps receives it (schema/sweep.schema.json, checked by one validator):
///   {"name", "base": {job spec fields}, "grid": {"D_over_dp": [...], "mu_s": [...], "e": [...],
///    "Lx_mm": [...]}, "replicas", "priority", "dry_run"}
/// The grid is the Cartesian product of its lists (an axis left out keeps the base's value);
/// replica r of a point has the packing seed base + r. Every point is checked as a job spec and
/// planned (its particle-steps) before anything is stored.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "engine/experiment/JobSpec.hpp"
#include "orchestrator/queue/JobQueue.hpp"

namespace poreflow::api {

/// A request refused, with the field it names ("grid.mu_s[2]") and the HTTP status (400, 413).
class RequestError : public std::runtime_error {
 public:
  RequestError(int status, std::string field, const std::string& message)
      : std::runtime_error(message), m_status(status), m_field(std::move(field)) {}
  int status() const { return m_status; }
  const std::string& field() const { return m_field; }

 private:
  int m_status;
  std::string m_field;
};

/// The grid's product times the replicas (the lists' and replicas' own bounds are the schema's).
inline constexpr std::size_t kMaxJobsPerSweep = 10000;

struct SweepRequest {
  queue::Submission submission;
  bool dry_run = false;
  double planned_particle_steps = 0;
};

/// The queue's row of a checked spec: its canonical form, hash, axes and study setup.
queue::NewJob newJobOf(const engine::experiment::JobSpec& spec, double planned_particle_steps);

/// schema/sweep.schema.json, compiled in.
const std::string& sweepSchemaText();

/// Parses and checks a sweep (already parsed JSON) against the sweep schema (with the engine's
/// validator, engine/experiment/JsonSchema.hpp, as the job spec is), then builds and checks
/// every point; throws RequestError naming the field.
SweepRequest parseSweepRequest(const nlohmann::json& body);

}  // namespace poreflow::api
