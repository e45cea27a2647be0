// Checkpoint round trip: bitwise continuation at 1 and 2 threads; damaged files refused.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/core/Checkpoint.hpp"
#include "engine/core/Error.hpp"
#include "engine/core/Insertion.hpp"
#include "engine/core/frame/Frame.hpp"

using namespace poreflow::engine;
namespace fs = std::filesystem;

namespace {

SimulationConfig config() {
  SimulationConfig c;
  c.materials = {Material{}};
  c.materials[0].name = "paper";
  c.box.hi_m = Vec3(3e-3, 3e-3, 8e-3);
  c.box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Open};
  Wall plate;
  plate.name = "plate";
  plate.velocity_m_per_s = Vec3(0, 0, -0.01);  // a moving wall: its position is state too
  c.walls = {plate};
  c.dt_s = 2.32e-6;
  c.seed = 42;
  return c;
}

std::unique_ptr<Simulation> pour(ThreadPool& pool, const SimulationConfig& c = config()) {
  auto sim = std::make_unique<Simulation>(c, pool);
  InsertionSpec spec;
  spec.count = 500;
  spec.radius_m = 1.5e-4;
  spec.region_hi_m = Vec3(3e-3, 3e-3, 8e-3);
  insertRandom(*sim, spec);
  return sim;
}

std::vector<double> state(const Simulation& sim) {
  const auto& p = sim.particles();
  std::vector<double> s;
  for (const auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.tx})
    s.insert(s.end(), a->begin(), a->end());
  s.push_back(sim.time());
  s.push_back(sim.walls().back().point_m.z());
  return s;
}

bool bitwiseEqual(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

class CheckpointThreads : public ::testing::TestWithParam<int> {
 protected:
  fs::path dir =
      fs::temp_directory_path() / ("poreflow_ckpt_" + std::to_string(::getpid()) + "_" + std::to_string(GetParam()));
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
};

}  // namespace

TEST_P(CheckpointThreads, RestoreContinuesBitwise) {
  ThreadPool pool(GetParam());
  auto unbroken = pour(pool);
  unbroken->run(1500);
  const std::string path = (dir / "a.ckpt").string();
  saveCheckpoint(*unbroken, path);
  unbroken->run(1500);  // crosses several rebuilds after the checkpoint

  auto restored = loadCheckpoint(path, pool);
  EXPECT_EQ(restored->stepCount(), 1500u);
  restored->run(1500);
  EXPECT_TRUE(bitwiseEqual(state(*unbroken), state(*restored)));
  EXPECT_EQ(unbroken->rebuildCount(), restored->rebuildCount());
  // The RNG continues too.
  EXPECT_EQ(unbroken->rng().next(), restored->rng().next());
}

TEST_P(CheckpointThreads, CheckpointOfOtherThreadCountContinuesBitwise) {
  ThreadPool one(1), many(GetParam());
  auto sim = pour(one);
  sim->run(1000);
  const std::string path = (dir / "b.ckpt").string();
  saveCheckpoint(*sim, path);
  sim->run(800);
  auto restored = loadCheckpoint(path, many);
  restored->run(800);
  EXPECT_TRUE(bitwiseEqual(state(*sim), state(*restored)));
}

INSTANTIATE_TEST_SUITE_P(Threads, CheckpointThreads, ::testing::Values(1, 2, 3));

// Format 3 keeps the model switches: a restored run goes on with the law it ran under.
TEST(Checkpoint, TheModelSwitchesAreRestored) {
  ThreadPool pool(1);
  SimulationConfig c = config();
  c.model.coulomb_cap = contact::ModelSwitches::CoulombCap::Spring;
  c.model.rolling_normal_force = contact::ModelSwitches::RollingNormalForce::Elastic;
  c.model.rolling_guard = false;
  c.model.rolling_resists_twist = false;
  c.model.frame_contact_radius = contact::ModelSwitches::FrameContactRadius::Sphere;
  c.model.frame_nodes = false;
  EXPECT_EQ(restoreFromBytes(checkpointBytes(*pour(pool, c)), pool, "memory")->config().model, c.model);
  EXPECT_EQ(restoreFromBytes(checkpointBytes(*pour(pool)), pool, "memory")->config().model, contact::ModelSwitches{});
}

// A simulation without particles restores too (its neighbour grid once asked for 1024^3 cells
// of size 0, and the restore hung clearing them).
TEST(Checkpoint, AnEmptySimulationRestores) {
  ThreadPool pool(1);
  const Simulation empty(config(), pool);
  const auto restored = restoreFromBytes(checkpointBytes(empty), pool, "memory");
  EXPECT_EQ(restored->particles().size(), 0u);
}

TEST(Checkpoint, DamagedFilesAreRefusedWithAClearError) {
  ThreadPool pool(1);
  auto sim = pour(pool);
  sim->run(200);
  const std::string bytes = checkpointBytes(*sim);
  auto refuse = [&](const std::string& data, const std::string& needle) {
    try {
      restoreFromBytes(data, pool, "test.ckpt");
      ADD_FAILURE() << "accepted a damaged checkpoint (" << needle << ")";
    } catch (const CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("test.ckpt"), std::string::npos) << e.what();
    }
  };
  refuse(bytes.substr(0, bytes.size() / 2), "truncated");
  refuse(bytes.substr(0, 10), "truncated");
  std::string flipped = bytes;
  flipped[bytes.size() / 3] ^= 0x10;
  refuse(flipped, "checksum");
  std::string magic = bytes;
  magic[0] = 'X';
  refuse(magic, "magic");
  std::string version = bytes;
  version[8] = 99;
  refuse(version, "version");
  refuse("", "truncated");
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Checkpoint, AtomicWriteLeavesNoTemporaryAndKeepsOldFileOnFailure) {
  ThreadPool pool(1);
  auto sim = pour(pool);
  const fs::path dir = fs::temp_directory_path() / ("poreflow_atomic_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "c.ckpt").string();
  saveCheckpoint(*sim, path);
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  // A failing write to the same path (its temporary name is taken by a directory, so the
  // write fails before a byte is written) throws and leaves the old file as it was.
  const std::string before = readBytes(path);
  sim->run(50);
  ASSERT_NE(checkpointBytes(*sim), before);
  fs::create_directory(path + ".tmp");
  EXPECT_THROW(saveCheckpoint(*sim, path), IoError);
  EXPECT_EQ(readBytes(path), before);
  fs::remove(path + ".tmp");
  EXPECT_NO_THROW(loadCheckpoint(path, pool));
  // And into a directory that does not exist.
  EXPECT_THROW(saveCheckpoint(*sim, (dir / "missing" / "c.ckpt").string()), IoError);
  EXPECT_THROW(loadCheckpoint((dir / "nope.ckpt").string(), pool), CheckpointError);
  fs::remove_all(dir);
}

namespace {

// A state in which every section holds something: a moving plate, the model switches off their
// defaults, rolling friction, pairs and walls with history, and a frame (a grate of struts too
// close for a sphere to pass, with nodes at their ends) on which spheres thrown down rest.
std::unique_ptr<Simulation> everySectionHeld(ThreadPool& pool) {
  SimulationConfig c = config();
  c.materials[0].rolling_friction = 0.3;
  c.model.coulomb_cap = contact::ModelSwitches::CoulombCap::Spring;
  c.model.frame_nodes = false;
  auto sim = std::make_unique<Simulation>(c, pool);
  auto f = std::make_shared<frame::Frame>();
  f->lo_m = Vec3(0, 0, 0);
  f->hi_m = Vec3(3e-3, 3e-3, 2e-3);
  f->periodic_y = true;  // as the box (a test of storage, not of contacts across the y faces)
  for (double y : {0.6e-3, 1.2e-3, 1.8e-3, 2.4e-3}) {
    f->struts.push_back({Vec3(0, y, 1e-3), Vec3(3e-3, y, 1e-3), 0.2e-3, 0.18e-3});
    f->nodes.push_back({Vec3(0, y, 1e-3), 0.2e-3});
    f->nodes.push_back({Vec3(3e-3, y, 1e-3), 0.2e-3});
  }
  sim->setFrame(f, 0);
  InsertionSpec spec;
  spec.count = 400;
  spec.radius_m = 1.5e-4;
  spec.region_lo_m = Vec3(0, 0, 1.3e-3);
  spec.region_hi_m = Vec3(3e-3, 3e-3, 5e-3);
  insertRandom(*sim, spec);
  for (double& vz : sim->mutableParticles().vz) vz = -0.5;
  sim->run(4000);
  return sim;
}

std::string sectionBytes(const CheckpointLayout& layout, std::size_t s) {
  const std::size_t end = s + 1 < layout.written.size() ? layout.written[s + 1].offset : layout.payload.size();
  return layout.payload.substr(layout.written[s].offset, end - layout.written[s].offset);
}

}  // namespace

// The reader and the writer are one description (Checkpoint.cpp, Archive.hpp): the reader
// finds every section where the writer put it, and a state written, read back and written
// again gives every section's bytes unchanged. A field read but not written (or the reverse)
// moves the reader's offsets; one kept by the simulation but left out of the description
// changes a section's bytes, or the continuation tests above.
TEST(Checkpoint, EverySectionRoundTripsExactly) {
  ThreadPool pool(2);
  auto sim = everySectionHeld(pool);
  // The state is not trivial in any section.
  ASSERT_FALSE(sim->pairHistory().empty());
  int frame_contacts = 0, wall_contacts = 0;
  for (std::size_t i = 0; i < sim->particles().size(); ++i) {
    frame_contacts += sim->frameContactCount(static_cast<ParticleIndex>(i));
    wall_contacts += sim->particles().x[i] < sim->particles().radius[i];  // on the wall at x = 0
  }
  ASSERT_GT(frame_contacts, 20);
  ASSERT_GT(wall_contacts, 0);

  const std::vector<std::string> expected = {"configuration",  "rng",   "clock", "particles", "walls",
                                             "neighbour list", "pairs", "frame", "end"};
  auto names = [](const std::vector<Archive::Section>& sections) {
    std::vector<std::string> n;
    for (const auto& s : sections) n.push_back(s.name);
    return n;
  };
  // Written with the list valid, and again after a particle is added (list invalid, pairs keyed).
  for (const bool list_valid : {true, false}) {
    if (!list_valid) sim->addParticle(Vec3(1.5e-3, 1.5e-3, 4.5e-3), Vec3::Zero(), Vec3::Zero(), 1.5e-4, 0);
    const CheckpointLayout first = checkpointLayout(*sim, pool);
    ASSERT_EQ(names(first.written), expected);
    ASSERT_EQ(first.read.size(), first.written.size());
    for (std::size_t s = 0; s < first.written.size(); ++s)
      EXPECT_EQ(first.read[s].offset, first.written[s].offset) << "section " << first.written[s].name;
    for (std::size_t s = 0; s + 1 < first.written.size(); ++s)
      EXPECT_LT(first.written[s].offset, first.written[s + 1].offset) << "empty section " << first.written[s].name;

    const auto restored = restoreFromBytes(checkpointBytes(*sim), pool, "memory");
    const CheckpointLayout second = checkpointLayout(*restored, pool);
    ASSERT_EQ(names(second.written), expected);
    for (std::size_t s = 0; s < expected.size(); ++s)
      EXPECT_EQ(sectionBytes(first, s), sectionBytes(second, s))
          << "section " << expected[s] << (list_valid ? "" : ", list invalid") << " differs after a round trip";
    EXPECT_EQ(first.payload, second.payload);
  }
}

// Files of formats 1 and 2 are still read. Each is made from a format 3 payload by taking out
// what its format lacks: 2 has no model switches (the six bytes before skin, max overlap and
// seed at the end of the configuration), 1 neither those nor the frame section.
TEST(Checkpoint, VersionsOneAndTwoAreStillRead) {
  ThreadPool pool(1);
  SimulationConfig c = config();
  c.model.coulomb_cap = contact::ModelSwitches::CoulombCap::Spring;  // lost in the older formats
  auto sim = pour(pool, c);
  sim->run(300);
  const CheckpointLayout layout = checkpointLayout(*sim, pool);
  auto offset = [&](const std::string& name) {
    for (const auto& s : layout.written)
      if (s.name == name) return s.offset;
    ADD_FAILURE() << "no section " << name;
    return std::size_t{0};
  };
  std::string v2 = layout.payload;
  v2.erase(offset("rng") - 3 * 8 - 6, 6);
  std::string v1 = v2;
  v1.erase(offset("frame") - 6, offset("end") - offset("frame"));  // a frameless run: one flag byte
  constexpr ContainerMagic kEngineMagic = {'P', 'F', 'C', 'K', 'P', 'T', '\0', '\n'};
  sim->run(200);
  for (const auto& [version, payload] : {std::pair{2u, v2}, std::pair{1u, v1}}) {
    auto restored = restoreFromBytes(packContainer(kEngineMagic, version, payload), pool, "old.ckpt");
    EXPECT_EQ(restored->config().model, contact::ModelSwitches{}) << "version " << version;
    restored->setModelSwitches(c.model);  // as a job restores its own switches
    restored->run(200);
    EXPECT_TRUE(bitwiseEqual(state(*restored), state(*sim))) << "version " << version;
  }
}
