#pragma once
/// @file EngineSpeed.hpp
/// The speed a job runs at on this daemon's workers, for the dry run's price: the jobs this
/// daemon's store finished (their planned particle-steps over their attempts' wall time), else
/// the running jobs' own live figure, else a short calibration of the engine on this machine
/// (engine/bench/SpeedCalibration.hpp), made once, at the first price that needs it.
#include <mutex>
#include <optional>
#include <string>

#include "engine/bench/SpeedCalibration.hpp"
#include "orchestrator/api/StudyReader.hpp"

namespace poreflow::api {

struct SpeedEstimate {
  double particle_steps_per_s = 0.0;
  std::string source;  ///< "finished_jobs", "running_jobs" or "calibration"
  std::string basis;   ///< how it was made, in words
};

class EngineSpeed {
 public:
  /// `threads_per_job`: the engine threads a job runs on; `calibration_s`: the calibration's wall time.
  explicit EngineSpeed(int threads_per_job, double calibration_s = 0.5)
      : m_threads(threads_per_job), m_calibration_s(calibration_s) {}

  SpeedEstimate estimate(StudyReader& reader);

 private:
  int m_threads;
  double m_calibration_s;
  std::mutex m_mutex;  ///< one calibration; prices asked meanwhile wait for it
  std::optional<engine::SpeedCalibration> m_calibration;
};

}  // namespace poreflow::api
