#include "orchestrator/api/EngineSpeed.hpp"

#include <cstdio>

namespace poreflow::api {

namespace {
/// A whole job (fill, settling, the frame, the flow) over the lattice's speed, measured on one
/// job of the project's machine (docs/service.md, "The dry run's price").
constexpr double kJobOverCalibration = 0.55;

template <class... Args>
std::string format(const char* pattern, Args... args) {
  char text[240];
  std::snprintf(text, sizeof text, pattern, args...);
  return text;
}
}  // namespace

SpeedEstimate EngineSpeed::estimate(StudyReader& reader) {
  if (const auto done = reader.jobParticleStepsPerSecond())
    return {*done, "finished_jobs",
            "the planned particle-steps of the jobs finished here over their attempts' wall time"};
  if (const auto running = reader.runningSpeed(); running.jobs > 0)
    return {running.particle_steps_per_s / running.jobs, "running_jobs",
            format("the mean live speed of the %d running job(s) (no job has finished yet)", running.jobs)};
  std::lock_guard lock(m_mutex);
  if (!m_calibration) m_calibration = engine::calibrateSpeed(m_threads, m_calibration_s);
  const auto& c = *m_calibration;
  return {kJobOverCalibration * c.particle_steps_per_s, "calibration",
          format("no job has run yet: the engine timed on this machine (%zu spheres of a bed at rest, %llu steps on "
                 "%d thread(s)) times %.2f, what a whole job ran at against it (docs/service.md)",
                 c.particles, static_cast<unsigned long long>(c.steps), c.threads, kJobOverCalibration)};
}

}  // namespace poreflow::api
