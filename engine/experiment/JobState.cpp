#include "engine/experiment/JobState.hpp"

#include <cstring>

#include "engine/core/Checkpoint.hpp"
#include "engine/core/Error.hpp"
#include "engine/experiment/JobSpec.hpp"

namespace poreflow::engine::experiment {

using json = nlohmann::json;

namespace {

constexpr ContainerMagic kMagic = {'P', 'F', 'J', 'O', 'B', 'C', 'K', '\n'};
/// The format before the container (poreflow 0.4): its own framing under this magic.
constexpr ContainerMagic kMagicFormat1 = {'P', 'F', 'J', 'O', 'B', '\0', '\0', '\n'};
constexpr std::uint32_t kJobCheckpointVersion = 2;

constexpr JobPhase kPhases[] = {JobPhase::Frame, JobPhase::Filling, JobPhase::Settling, JobPhase::Flowing,
                                JobPhase::Done};

JobPhase phaseFromName(const std::string& name) {
  for (JobPhase p : kPhases)
    if (name == phaseName(p)) return p;
  throw CheckpointError("job checkpoint: unknown phase '" + name + "'");
}

}  // namespace

const char* phaseName(JobPhase phase) {
  switch (phase) {
    case JobPhase::Frame:
      return "frame";
    case JobPhase::Filling:
      return "filling";
    case JobPhase::Settling:
      return "settling";
    case JobPhase::Flowing:
      return "flowing";
    case JobPhase::Done:
      return "done";
  }
  return "?";
}

json JobState::toJson() const {
  return {{"phase", phaseName(phase)},
          {"phase_steps", phase_steps},
          {"wall_s", wall_s},
          {"particle_steps", particle_steps},
          {"settle_steps", settle_steps},
          {"fill_top_m", fill_top_m},
          {"fill_steps", fill_steps},
          {"fill_increment", fill_increment},
          {"release_wall_s", release_wall_s},
          {"release_bed_phi", release_bed_phi},
          {"release_pore_phi", release_pore_phi},
          {"clogs_reported", clogs_reported},
          {"ended_by", ended_by},
          {"extended_from", extended_from},
          {"fill_reused", fill_reused},
          {"settled_fill", settled_fill},
          {"measurements", m.toJson()}};
}

JobState JobState::fromJson(const json& j) {
  JobState s;
  s.phase = phaseFromName(j.at("phase"));
  s.phase_steps = j.at("phase_steps");
  s.wall_s = j.at("wall_s");
  s.particle_steps = j.at("particle_steps");
  s.settle_steps = j.at("settle_steps");
  s.fill_top_m = j.at("fill_top_m");
  // Checkpoints from before the growth fill have none of these: 0, as before a release.
  s.fill_steps = j.value("fill_steps", std::uint64_t{0});
  s.fill_increment = j.value("fill_increment", 0);  // none before the growth checkpointed
  s.release_wall_s = j.value("release_wall_s", 0.0);
  s.release_bed_phi = j.value("release_bed_phi", 0.0);
  s.release_pore_phi = j.value("release_pore_phi", 0.0);
  s.clogs_reported = j.at("clogs_reported");
  s.ended_by = j.at("ended_by");
  s.extended_from = j.at("extended_from");
  s.fill_reused = j.value("fill_reused", json());
  s.settled_fill = j.value("settled_fill", false);  // none in checkpoints from before fills were kept
  s.m = Measurements::fromJson(j.at("measurements"));
  return s;
}

bool continuesFrom(const JobSpec& spec, const JobCheckpoint& c) {
  if (c.spec_hash == spec.hash) return false;
  std::string fields;
  for (const auto& d : specDifferences(c.spec, spec.canonical)) fields += (fields.empty() ? "" : ", ") + d;
  if (c.setup_hash != spec.setup_hash)
    throw InputError("job checkpoint: it belongs to another job (it differs in " + fields + ")");
  if (spec.U0_m_per_s)
    throw InputError(
        "job checkpoint: a plate-controlled run cannot be extended (the box's depth follows the "
        "window); it differs in " +
        fields);
  const double flowed_s = c.spec.at("window").at("t_max_s").get<double>();
  if (c.state.phase == JobPhase::Done && spec.t_max_s < flowed_s)
    throw InputError("job checkpoint: its window ran to t_max_s = " + std::to_string(flowed_s) +
                     " s; a window can be extended, not shortened (window.t_max_s " + std::to_string(spec.t_max_s) +
                     ")");
  return true;
}

std::string packJobCheckpoint(const JobSpec& spec, const JobState& state, const Simulation& sim) {
  const std::string head =
      json{{"version", poreflowVersion()}, {"engine_source", engineSourceHash()}, {"spec", spec.canonical},
           {"spec_hash", spec.hash},       {"setup_hash", spec.setup_hash},       {"state", state.toJson()}}
          .dump();
  std::string payload;
  const std::uint64_t n = head.size();
  payload.append(reinterpret_cast<const char*>(&n), sizeof n);
  payload += head;
  payload += checkpointBytes(sim);
  return packContainer(kMagic, kJobCheckpointVersion, payload);
}

JobCheckpoint unpackJobCheckpoint(std::string_view bytes, const std::string& source) {
  if (bytes.size() >= sizeof kMagicFormat1 && std::memcmp(bytes.data(), kMagicFormat1, sizeof kMagicFormat1) == 0)
    throw CheckpointError(source +
                          ": a job checkpoint of poreflow 0.4 (format 1), which this version does not "
                          "read: run the job again");
  const Container c = unpackContainer(bytes, kMagic, source);
  if (c.version != kJobCheckpointVersion)
    throw CheckpointError(source + ": unsupported job checkpoint version " + std::to_string(c.version) +
                          " (this build reads " + std::to_string(kJobCheckpointVersion) + ")");
  std::uint64_t n = 0;
  if (c.payload.size() < sizeof n) throw CheckpointError(source + ": inconsistent lengths");
  std::memcpy(&n, c.payload.data(), sizeof n);
  if (n > c.payload.size() - sizeof n) throw CheckpointError(source + ": inconsistent lengths");
  JobCheckpoint out;
  try {
    const json head = json::parse(c.payload.substr(sizeof n, n));
    out.version = head.at("version");
    out.engine_source = head.value("engine_source", "");
    out.spec = head.at("spec");
    out.spec_hash = head.at("spec_hash");
    out.setup_hash = head.at("setup_hash");
    out.state = JobState::fromJson(head.at("state"));
  } catch (const json::exception& e) {
    throw CheckpointError(source + ": bad job state: " + e.what());
  }
  out.engine = std::string(c.payload.substr(sizeof n + n));
  return out;
}

}  // namespace poreflow::engine::experiment
