#include "engine/io/SceneRunner.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "engine/core/Error.hpp"
#include "engine/io/VtkWriter.hpp"

namespace poreflow::engine {

namespace {

void writeRows(const Simulation& sim, const Scene& scene, std::ostream& out, const std::vector<ParticleId>& ids) {
  const ParticleStore& p = sim.particles();
  auto row = [&](ParticleIndex i) {
    const ContactSummary cs = sim.contactSummary(i);
    if (scene.output.format == TrajectoryOutput::Format::Csv) {
      char buf[512];
      std::snprintf(buf, sizeof buf,
                    "%llu,%.9g,%u,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%."
                    "12g,%.12g,%d,%.12g\n",
                    static_cast<unsigned long long>(sim.stepCount()), sim.time(), p.id[i], p.x[i], p.y[i], p.z[i],
                    p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i], p.fx[i], p.fy[i], p.fz[i], cs.contacts,
                    cs.max_overlap_m);
      out << buf;
    } else {
      nlohmann::json j = {{"step", sim.stepCount()},
                          {"time_s", sim.time()},
                          {"id", p.id[i]},
                          {"position_m", {p.x[i], p.y[i], p.z[i]}},
                          {"velocity_m_per_s", {p.vx[i], p.vy[i], p.vz[i]}},
                          {"omega_rad_per_s", {p.wx[i], p.wy[i], p.wz[i]}},
                          {"contact_force_N", {p.fx[i], p.fy[i], p.fz[i]}},
                          {"contacts", cs.contacts},
                          {"max_overlap_m", cs.max_overlap_m}};
      out << j.dump() << '\n';
    }
  };
  if (ids.empty()) {
    for (std::size_t i = 0; i < p.size(); ++i) row(static_cast<ParticleIndex>(i));
  } else {
    for (ParticleId pid : ids)
      if (auto i = sim.indexOf(pid)) row(*i);
  }
}

}  // namespace

std::uint64_t runScene(const Scene& scene, std::ostream& out,
                       const std::function<void(const SceneProgress&)>& progress) {
  // More threads than usable CPUs would only wait on each other; the trajectory is the same.
  ThreadPool pool(std::min(scene.threads, usableCpus()));
  Simulation sim(scene.config, pool);
  for (const auto& sp : scene.particles)
    sim.addParticle(sp.position_m, sp.velocity_m_per_s, sp.omega_rad_per_s, sp.radius_m, sp.material);
  if (scene.insert) insertRandom(sim, *scene.insert);
  for (ParticleId pid : scene.output.particles)
    if (pid >= sim.nextId()) throw InputError("scene.output.particles: no particle with id " + std::to_string(pid));

  if (scene.output.format == TrajectoryOutput::Format::Csv)
    out << "step,time_s,id,x_m,y_m,z_m,vx_m_per_s,vy_m_per_s,vz_m_per_s,wx_rad_per_s,"
           "wy_rad_per_s,wz_rad_per_s,fx_N,fy_N,fz_N,contacts,max_overlap_m\n";
  sim.prepare();
  writeRows(sim, scene, out, scene.output.particles);
  if (scene.vtk.every) {  // the snapshots' folder, as the scene names it (relative to here)
    const std::filesystem::path folder = std::filesystem::path(scene.vtk.prefix).parent_path();
    std::error_code ec;
    if (!folder.empty()) std::filesystem::create_directories(folder, ec);
    if (ec) throw IoError("cannot create the VTK folder " + folder.string() + ": " + ec.message());
  }
  auto vtk = [&] {
    if (scene.vtk.every && sim.stepCount() % scene.vtk.every == 0) {
      char name[32];
      std::snprintf(name, sizeof name, "_%010llu.vtk", static_cast<unsigned long long>(sim.stepCount()));
      writeParticlesVtk(sim, scene.vtk.prefix + name);
    }
  };
  vtk();
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start;
  for (std::uint64_t s = 1; s <= scene.steps; ++s) {
    sim.step();
    if (s % scene.output.every == 0 || s == scene.steps) writeRows(sim, scene, out, scene.output.particles);
    vtk();
    const auto now = std::chrono::steady_clock::now();
    if (progress && (now - last_report > std::chrono::seconds(1) || s == scene.steps)) {
      last_report = now;
      const double wall = std::chrono::duration<double>(now - start).count();
      progress(
          {s, scene.steps, sim.time(), wall, wall / static_cast<double>(s) * static_cast<double>(scene.steps - s)});
    }
  }
  return sim.stepCount();
}

}  // namespace poreflow::engine
