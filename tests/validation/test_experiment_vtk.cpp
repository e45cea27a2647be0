// VTK output of a job (RunOptions::vtk_every_s): the frame's surface once, and a particle
// snapshot every vtk_every_s of simulated time, numbered by that time, so a run stopped and
// resumed writes the same files under the same names as an unbroken run. The job is small
// (D/dp = 2, ~430 spheres, ends by arrest in ~0.1 s of flow).
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "engine/experiment/Experiment.hpp"

using namespace poreflow::engine::experiment;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

const json kJob = json::parse(R"({"D_over_dp": 2.0, "Lz_mm": 3, "bed_height_mm": 2,
                                  "window": {"t_max_s": 1.0, "arrest_s": 0.02}})");

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The particle snapshots of a directory, by name.
std::map<std::string, std::string> snapshots(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().starts_with("particles_")) out[e.path().filename().string()] = slurp(e.path());
  return out;
}

}  // namespace

TEST(ExperimentVtk, SnapshotsAreNumberedBySimulatedTimeAcrossAResume) {
  const fs::path root = fs::temp_directory_path() / ("poreflow-vtk-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "unbroken");
  fs::create_directories(root / "resumed");
  RunOptions options;
  options.vtk_every_s = 0.01;
  options.checkpoint_every_s = 0.0;
  options.vtk_dir = (root / "unbroken").string();
  std::vector<std::string> checkpoints;
  JobHooks hooks;
  hooks.checkpoint = [&](const std::string& b) { checkpoints.push_back(b); };
  const JobRun run = runJob(parseJobSpec(kJob), options, hooks);
  ASSERT_TRUE(run.completed);
  ASSERT_GT(checkpoints.size(), 4u);

  // The frame once, as legacy VTK polygons in metres.
  const std::string frame = slurp(root / "unbroken" / "frame.vtk");
  EXPECT_TRUE(frame.starts_with("# vtk DataFile")) << frame.substr(0, 40);
  EXPECT_NE(frame.find("POLYGONS"), std::string::npos);
  // One particle snapshot per 0.01 s of simulated time, numbered consecutively.
  const auto all = snapshots(root / "unbroken");
  ASSERT_GT(all.size(), 10u);
  std::size_t first = 0, last = 0;
  std::sscanf(all.begin()->first.c_str(), "particles_%zu.vtk", &first);
  std::sscanf(all.rbegin()->first.c_str(), "particles_%zu.vtk", &last);
  EXPECT_EQ(last - first + 1, all.size());
  EXPECT_NE(all.begin()->second.find("POINTS"), std::string::npos);

  // Resumed from a checkpoint in the middle of the flow into another directory: the snapshots
  // after it have the unbroken run's names and bytes, and none before it are written again.
  options.vtk_dir = (root / "resumed").string();
  const JobRun resumed = runJob(parseJobSpec(kJob), options, JobHooks{}, checkpoints[checkpoints.size() / 2]);
  ASSERT_TRUE(resumed.completed);
  const auto later = snapshots(root / "resumed");
  ASSERT_FALSE(later.empty());
  EXPECT_LT(later.size(), all.size());
  for (const auto& [name, bytes] : later) {
    ASSERT_TRUE(all.contains(name)) << name << " is not a snapshot of the unbroken run";
    EXPECT_EQ(bytes, all.at(name)) << name;
  }
  EXPECT_EQ(later.rbegin()->first, all.rbegin()->first);
  EXPECT_TRUE(fs::exists(root / "resumed" / "frame.vtk"));
  fs::remove_all(root);
}
