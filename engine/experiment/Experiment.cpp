#include "engine/experiment/Experiment.hpp"

#include <algorithm>
#include <cmath>

#include "engine/core/Constants.hpp"
#include "engine/core/Material.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/core/TimeStep.hpp"
#include "engine/experiment/JobRunner.hpp"
#include "engine/experiment/JobSetup.hpp"

#ifndef POREFLOW_VERSION
#error "POREFLOW_VERSION comes from CMake's project(VERSION)"
#endif

namespace poreflow::engine::experiment {

using json = nlohmann::json;

const char* poreflowVersion() { return POREFLOW_VERSION; }

json JobProgress::toJson() const {
  json j = {{"phase", phaseName(phase)},
            {"sim_time_s", sim_time_s},
            {"particles", particles},
            {"particle_steps_per_s", particle_steps_per_s},
            {"ke_ratio", ke_ratio},
            {"particle_steps", particle_steps},
            {"eta_s", eta_s >= 0 ? json(eta_s) : json(nullptr)}};
  switch (phase) {
    case JobPhase::Filling:
      if (fill_method == FillMethod::Growth)
        j["fill"] = {{"method", "growth"},
                     {"increment", fill_increment},
                     {"increments", fill_increments},
                     {"radius_fraction", fill_radius_fraction}};
      else j["fill"] = {{"method", "rounds"}, {"round", fill_round}, {"placed", fill_placed}, {"target", fill_target}};
      break;
    case JobPhase::Settling:
      j["ke_target"] = ke_target;
      break;
    case JobPhase::Flowing:
    case JobPhase::Done:
      j["flow_time_s"] = flow_time_s;
      j["target_s"] = target_s;
      j["exits"] = exits;
      j["clogs"] = clogs;
      j["Q_kg_per_s"] = Q_kg_per_s;
      j["Q_interval_s"] = Q_interval_s;
      break;
    case JobPhase::Frame:
      break;
  }
  return j;
}

json JobPlan::toJson() const {
  return {{"cells", cells},
          {"D_mm_estimate", 1e3 * D_m},
          {"dp_mm_estimate", 1e3 * dp_m},
          {"particles_estimate", particles},
          {"dt_s", dt_s},
          {"steps_per_simulated_s", steps_per_simulated_s},
          {"window_steps", window_steps},
          {"particle_steps_estimate", particle_steps}};
}

JobPlan planJob(const JobSpec& spec) {
  const JobSize z = estimateJobSize(spec);
  checkParticleCap(static_cast<double>(z.particles_at_least), "at least ");
  Material m;
  m.youngs_modulus_Pa = spec.E_Pa;
  m.poisson_ratio = spec.nu;
  m.density_kg_m3 = spec.rho_p_kg_m3;
  JobPlan p;
  p.cells = z.cells;
  p.D_m = z.D_m;
  p.dp_m = z.dp_m;
  p.particles = z.particles;
  p.dt_s = spec.dt_fraction * rayleighTime(0.5 * z.dp_m, m);
  p.steps_per_simulated_s = 1.0 / p.dt_s;
  p.window_steps = spec.t_max_s / p.dt_s;
  // The fill, then the settling.
  const double fill_steps = spec.fill == FillMethod::Growth ? static_cast<double>(kGrowSteps) : 0.0;
  const double settle_steps = plannedSettle_s(spec, p.dp_m) / p.dt_s;
  p.particle_steps = static_cast<double>(p.particles) * (p.window_steps + fill_steps + settle_steps);
  return p;
}

JobRun runJob(const JobSpec& spec, const RunOptions& options, const JobHooks& hooks,
              const std::optional<std::string>& resume) {
  RunOptions o = options;
  o.threads = std::clamp(o.threads, 1, usableCpus());
  JobRunner runner(spec, o, hooks);
  return runner.run(resume);
}

}  // namespace poreflow::engine::experiment
