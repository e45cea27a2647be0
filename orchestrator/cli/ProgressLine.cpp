#include "orchestrator/cli/ProgressLine.hpp"

#include <cstdio>

namespace poreflow::cli {

using namespace poreflow::engine::experiment;

std::string clock(double s) {
  if (s < 0) return "?";
  char buf[32];
  const long t = static_cast<long>(s + 0.5);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

std::string progressLine(const JobProgress& p) {
  char line[320];
  const char* phase = phaseName(p.phase);
  switch (p.phase) {
    case JobPhase::Frame:
      std::snprintf(line, sizeof line, "[frame] building the frame");
      break;
    case JobPhase::Filling:
      if (p.fill_method == FillMethod::Growth)
        std::snprintf(line, sizeof line,
                      "[filling] t = %.4f s  %zu particles growing in place: %d of %d increments, radius %.3f of full"
                      "  %.3g p-steps/s  ETA %s",
                      p.sim_time_s, p.particles, p.fill_increment, p.fill_increments, p.fill_radius_fraction,
                      p.particle_steps_per_s, clock(p.eta_s).c_str());
      else
        std::snprintf(line, sizeof line, "[filling] round %d: %zu of at most %zu spheres in the frame  %.3g p-steps/s",
                      p.fill_round, p.fill_placed, p.fill_target, p.particle_steps_per_s);
      break;
    case JobPhase::Settling:
      std::snprintf(line, sizeof line,
                    "[settling] t = %.4f s  %zu particles  KE/(m g dp) %.3g -> %.3g  %.3g p-steps/s  ETA %s",
                    p.sim_time_s, p.particles, p.ke_ratio, p.ke_target, p.particle_steps_per_s, clock(p.eta_s).c_str());
      break;
    case JobPhase::Flowing:
    case JobPhase::Done:
      std::snprintf(line, sizeof line,
                    "[%s] t = %.4f / %.4g s  exits %llu  clogs %llu  Q %.3g kg/s over %.3g s  %zu particles  %.3g "
                    "p-steps/s  ETA %s",
                    phase, p.flow_time_s, p.target_s, static_cast<unsigned long long>(p.exits),
                    static_cast<unsigned long long>(p.clogs), p.Q_kg_per_s, p.Q_interval_s, p.particles,
                    p.particle_steps_per_s, clock(p.eta_s).c_str());
      break;
  }
  return line;
}

void printProgress(const JobProgress& p, bool tty) {
  std::fprintf(stderr, tty ? "\r%-150s" : "%s\n", progressLine(p).c_str());
  if (tty && p.phase == JobPhase::Done) std::fputc('\n', stderr);
  std::fflush(stderr);
}

}  // namespace poreflow::cli
