#pragma once
/// @file StudyReader.hpp
/// The API's read side: sweeps, jobs, attempts and results as JSON, from a read-only
/// connection (each HTTP thread has its own), so that reads never wait on the writer.
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "orchestrator/store/Database.hpp"

namespace poreflow::api {

struct JobFilter {
  std::optional<std::int64_t> sweep_id;
  std::optional<std::string> state;
  std::optional<std::string> setup;  ///< a study setup's hash
  /// Axis ranges, inclusive: axis name (D_over_dp, mu_s, e, Lx_mm) -> [min, max].
  std::map<std::string, std::pair<double, double>> ranges;
  std::int64_t limit = 100, offset = 0;
};

class StudyReader {
 public:
  explicit StudyReader(store::Database& reader) : m_db(reader) {}

  /// {"sweeps": [...], "total", "limit", "offset"}: the sweeps whose name holds `name` (all when
  /// empty), in id order, one page.
  nlohmann::json sweeps(std::int64_t limit = 100, std::int64_t offset = 0, const std::string& name = "");
  /// nullopt for an unknown id.
  std::optional<nlohmann::json> sweep(std::int64_t id);
  nlohmann::json jobs(const JobFilter& filter);
  std::optional<nlohmann::json> job(std::int64_t id);
  /// The path (relative to the data directory) of a done job's result or series file.
  std::optional<std::string> resultFile(std::int64_t job_id, bool series);
  /// The speed of one job on this store's workers: the planned particle-steps of the finished
  /// jobs over the wall time of their attempts; nullopt before a job has finished.
  std::optional<double> jobParticleStepsPerSecond();
  /// The running jobs' live speed (their progress's particle_steps_per_s): the sum, and how many
  /// report one.
  struct RunningSpeed {
    double particle_steps_per_s = 0;
    int jobs = 0;
  };
  RunningSpeed runningSpeed();
  /// Jobs per state over the whole store.
  nlohmann::json stateCounts();

 private:
  nlohmann::json sweepSummary(std::int64_t id, const std::string& name, int priority, double created_at);
  store::Database& m_db;
};

}  // namespace poreflow::api
