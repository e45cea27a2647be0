#include "orchestrator/api/EngineSpeed.hpp"

#include <cstdio>

namespace poreflow::api {

namespace {
/// A whole job (fill, settling, the frame, the flow) over the lattice's speed, measured on one
/// job of the project's machine (docs/service.md, "The dry run's price").
constexpr double kJobOverCalibration = 0.55;

std::string format(const char* pattern, double a, double b = 0, double c = 0) {
  char text[200];
  std::snprintf(text, sizeof text, pattern, a, b, c);
  return text;
}
}  // namespace

SpeedEstimate EngineSpeed::estimate(StudyReader& reader) {
  if (const auto done = reader.jobParticleStepsPerSecond())
    return {*done, "finished_jobs",
            "the planned particle-steps of the jobs finished here over their attempts' wall time"};
  if (const auto running = reader.runningSpeed(); running.jobs > 0)
    return {running.particle_steps_per_s / running.jobs, "running_jobs",
            format("the mean live speed of the %.0f running job(s) (no job has finished yet)", running.jobs)};
  std::lock_guard lock(m_mutex);
  if (!m_calibration) m_calibration = engine::calibrateSpeed(m_threads, m_calibration_s);
  const auto& c = *m_calibration;
  return {kJobOverCalibration * c.particle_steps_per_s, "calibration",
          format("no job has run yet: the engine timed on this machine (%.0f spheres of a bed at rest, %.0f steps on "
                 "%.0f thread(s)) times 0.55, what a whole job ran at against it (docs/service.md)",
                 static_cast<double>(c.particles), static_cast<double>(c.steps), c.threads)};
}

}  // namespace poreflow::api
