// The physics against committed references (issue 24, section 1): three small cases (a bed
// poured onto a floor, the same draining through an orifice plate with spheres removed below it,
// and a bed on a hand-built frame of struts and nodes), run a fixed number of steps at 1 and 3
// threads, must give bit for bit the state recorded in tests/regression/physics_reference.json:
// each particle array (positions, velocities, spins, contact forces and torques, in particle
// order) and the whole checkpoint, which adds the tangential and rolling history of every pair,
// wall and frame contact. A run-to-run determinism test cannot see a change that moves the
// physics the same way at every thread count; this one does.
//
// A change meant to alter the results (a new contact law term, another integration order)
// regenerates the references with
//   POREFLOW_WRITE_REFERENCES=1 build/tests/test_physics_reference
// and commits the file with the reason (docs/validation.md, "Physics references").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/bench/BenchCases.hpp"
#include "engine/core/Checkpoint.hpp"
#include "engine/core/Fnv1a.hpp"
#include "engine/core/Insertion.hpp"
#include "engine/core/Simulation.hpp"
#include "engine/core/ThreadPool.hpp"
#include "engine/core/frame/Frame.hpp"

using namespace poreflow::engine;
using json = nlohmann::json;

namespace {

const std::string kReferencePath = std::string(POREFLOW_SOURCE_DIR) + "/tests/regression/physics_reference.json";
constexpr std::size_t kParticles = 1500;
constexpr std::uint64_t kSteps = 3000;

std::string hex(std::uint64_t v) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(v));
  return text;
}

template <class T>
std::string hashOf(const std::vector<T>& a) {
  return hex(fnv1a64(std::string_view(reinterpret_cast<const char*>(a.data()), a.size() * sizeof(T))));
}

/// 1,500 bench spheres (dp 0.3 mm) inserted at random in 6 mm of the bench's 6 x 3 mm box and
/// stirred (a fixed pattern), so that most collide and many come to rest in contact.
void pourInto(Simulation& sim, double z_lo_m, double stir = 1.0) {
  InsertionSpec spec;
  spec.count = kParticles;
  spec.radius_m = 0.5 * kBenchDiameter_m;
  spec.region_lo_m = Vec3(0.0, 0.0, z_lo_m);
  spec.region_hi_m = Vec3(6e-3, 3e-3, z_lo_m + 6e-3);
  insertRandom(sim, spec);
  // The pattern from integer hashes, not libm: sin and cos may differ in the last bit between
  // glibc's variants for CPUs with and without FMA, and the references must not.
  const auto pattern = [](std::size_t i, std::uint64_t salt) {  // in [-0.5, 0.5)
    const std::uint64_t h = (static_cast<std::uint64_t>(i) + 1) * 0x9e3779b97f4a7c15ULL ^ salt;
    return static_cast<double>((h >> 11) % 1000) / 1000.0 - 0.5;
  };
  auto& p = sim.mutableParticles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] = stir * 0.4 * pattern(i, 1);
    p.vy[i] = stir * 0.4 * pattern(i, 2);
    p.vz[i] = -stir * 0.3 * (pattern(i, 3) + 0.5);
    p.wx[i] = stir * 400.0 * pattern(i, 4);
  }
}

std::unique_ptr<Simulation> bedCase(ThreadPool& pool) {
  auto sim = std::make_unique<Simulation>(benchConfig(), pool);
  pourInto(*sim, 0.0);
  return sim;
}

/// The bed on a 0.1 mm plate at z = 0 with a hole of 5 dp, no floor; spheres below -1 mm are
/// removed every 100 steps (their histories compacted away).
std::unique_ptr<Simulation> orificeCase(ThreadPool& pool) {
  auto sim = makeOrificeBox(pool, 5.0 * kBenchDiameter_m);
  pourInto(*sim, 0.0);
  return sim;
}

/// The bed poured onto a floor through a grid of struts at z = 1 mm (two along x, three short
/// ones along y, tapered) with nodes where they cross: pair, wall, strut and node contacts.
std::unique_ptr<Simulation> frameCase(ThreadPool& pool) {
  const SimulationConfig c = benchConfig();
  auto sim = std::make_unique<Simulation>(c, pool);
  auto f = std::make_shared<frame::Frame>();
  f->lo_m = c.box.lo_m;
  f->hi_m = Vec3(c.box.hi_m.x(), c.box.hi_m.y(), 2e-3);
  f->periodic_y = true;  // its parts keep 0.9 mm from the y faces: no contact needs an image
  const double z = 1e-3, r_end = 0.12e-3, r_mid = 0.09e-3;
  // Every strut end at a node, as in a Voronoi frame (each cell vertex is one): with nodes on,
  // a strut's ends are open, and a sphere beside a bare end would cross into it unopposed.
  for (const double y : {0.9e-3, 2.1e-3}) {
    f->struts.push_back({Vec3(0.2e-3, y, z), Vec3(5.8e-3, y, z), r_end, r_mid});
    for (const double x : {0.2e-3, 5.8e-3}) f->nodes.push_back({Vec3(x, y, z), 0.15e-3});
  }
  for (const double x : {1.5e-3, 3.0e-3, 4.5e-3}) {
    f->struts.push_back({Vec3(x, 0.9e-3, z), Vec3(x, 2.1e-3, z), r_end, r_mid});
    for (const double y : {0.9e-3, 2.1e-3}) f->nodes.push_back({Vec3(x, y, z), 0.15e-3});
  }
  sim->setFrame(f, 0);
  pourInto(*sim, 0.0);  // among, below and above the struts, placed clear of them
  return sim;
}

struct Case {
  const char* name;
  std::function<std::unique_ptr<Simulation>(ThreadPool&)> build;
  bool remove_below = false;
};

const std::vector<Case>& cases() {
  static const std::vector<Case> all = {{"bed", bedCase}, {"orifice", orificeCase, true}, {"frame", frameCase}};
  return all;
}

/// The case run kSteps at `threads`: every array's hash, the checkpoint's, and plain figures a
/// person can read when a hash differs.
json record(const Case& c, int threads) {
  ThreadPool pool(threads);
  auto sim = c.build(pool);
  for (std::uint64_t done = 0; done < kSteps; done += 100) {
    sim->run(100);
    if (!c.remove_below) continue;
    std::vector<char> gone(sim->particles().size(), 0);
    for (std::size_t i = 0; i < gone.size(); ++i) gone[i] = sim->particles().z[i] < -1e-3;
    sim->removeParticles(gone);
  }
  const ParticleStore& p = sim->particles();
  json arrays = json::object();
  const std::pair<const char*, const std::vector<double>*> named[] = {
      {"x", &p.x},   {"y", &p.y},   {"z", &p.z},   {"vx", &p.vx}, {"vy", &p.vy},
      {"vz", &p.vz}, {"wx", &p.wx}, {"wy", &p.wy}, {"wz", &p.wz}, {"fx", &p.fx},
      {"fy", &p.fy}, {"fz", &p.fz}, {"tx", &p.tx}, {"ty", &p.ty}, {"tz", &p.tz}};
  for (const auto& [name, a] : named) arrays[name] = hashOf(*a);
  arrays["id"] = hashOf(p.id);
  double sum_fz = 0, max_z = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    sum_fz += p.fz[i];
    max_z = std::max(max_z, p.z[i]);
  }
  return {{"particles", p.size()}, {"steps", sim->stepCount()},
          {"arrays", arrays},      {"checkpoint", hex(fnv1a64(checkpointBytes(*sim)))},
          {"sum_fz_N", sum_fz},    {"max_z_m", max_z}};
}

json readReferences() {
  std::ifstream in(kReferencePath);
  if (!in) return json::object();
  return json::parse(in);
}

/// What differs between two records, in words.
std::string differences(const json& want, const json& got) {
  std::string out;
  for (const auto& [key, v] : want.items())
    if (key == "arrays") {
      for (const auto& [array, h] : v.items())
        if (got["arrays"][array] != h) out += " " + array;
    } else if (got[key] != v) {
      out += " " + key + " (" + v.dump() + " -> " + got[key].dump() + ")";
    }
  return out;
}

}  // namespace

TEST(PhysicsReference, EachCaseMatchesItsCommittedStateAtOneAndThreeThreads) {
  if (std::getenv("POREFLOW_WRITE_REFERENCES")) {
    json out = json::object();
    for (const Case& c : cases()) out[c.name] = record(c, 1);
    std::ofstream(kReferencePath) << out.dump(2) << "\n";
    GTEST_SKIP() << "wrote " << kReferencePath << ": commit it with the reason the physics moved";
  }
  const json references = readReferences();
  for (const Case& c : cases()) {
    ASSERT_TRUE(references.contains(c.name)) << "no reference for " << c.name << " in " << kReferencePath;
    for (const int threads : {1, 3}) {
      const json got = record(c, threads);
      const std::string diff = differences(references[c.name], got);
      EXPECT_TRUE(diff.empty()) << "case " << c.name << " at " << threads << " thread(s) left its reference:" << diff
                                << ".\nIf the change is meant to alter results, regenerate with "
                                   "POREFLOW_WRITE_REFERENCES=1 build/tests/test_physics_reference and commit "
                                << kReferencePath << " with the reason; if not, the change moved the physics.";
    }
  }
}

// The references are a real run's: a case has contacts to test (forces on most spheres) and the
// orifice case lost spheres through its hole, so that the compaction of histories is covered.
TEST(PhysicsReference, TheCasesExerciseContactsAndRemoval) {
  const json references = readReferences();
  ASSERT_TRUE(references.contains("orifice"));
  EXPECT_LT(references["orifice"]["particles"].get<std::size_t>(), kParticles);
  EXPECT_EQ(references["bed"]["particles"].get<std::size_t>(), kParticles);
  for (const char* name : {"bed", "frame"}) EXPECT_GT(references[name]["sum_fz_N"].get<double>(), 0.0) << name;
  // Spheres rest on the struts and nodes of the frame case: within reach of a part's surface.
  ThreadPool pool(1);
  auto sim = frameCase(pool);
  sim->run(kSteps);
  const ParticleStore& p = sim->particles();
  const frame::Frame& f = *sim->frame();
  int touching = 0;
  for (ParticleIndex i = 0; i < p.size(); ++i) {
    const Vec3 c = p.position(i);
    bool touches = false;
    for (const auto& st : f.struts) {
      const Vec3 axis = st.b_m - st.a_m;
      const double t = std::clamp((c - st.a_m).dot(axis) / axis.squaredNorm(), 0.0, 1.0);
      touches |= (c - (st.a_m + t * axis)).norm() < p.radius[i] + st.end_radius_m;
    }
    for (const auto& n : f.nodes) touches |= (c - n.centre_m).norm() < p.radius[i] + n.radius_m;
    touching += touches;
  }
  EXPECT_GT(touching, 20) << "spheres within reach of the frame's parts";
}
