// The kept fills (orchestrator/jobdir/FillCache.hpp) on a real directory: what is kept is found
// whole under its hash, a second keep replaces it whole, a name that is no fill hash never becomes
// a path, and writers of one fill at once leave one whole file and no temporaries.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "engine/core/Error.hpp"
#include "orchestrator/jobdir/FillCache.hpp"

using poreflow::jobdir::FillCache;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("fill-cache-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::vector<std::string> namesIn(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  return out;
}

}  // namespace

TEST(FillCache, KeepsAFillWholeUnderItsHashAndASecondKeepReplacesIt) {
  const fs::path dir = scratch("keep") / "fills";
  const FillCache cache(dir);
  const std::string hash = "0123456789abcdef", bytes("fill\0bytes\xff", 11);
  EXPECT_FALSE(cache.find(hash));  // nothing kept, no directory yet
  EXPECT_FALSE(fs::exists(dir));
  cache.keep(hash, bytes);
  EXPECT_EQ(namesIn(dir), std::vector<std::string>{hash + ".pffill"});
  EXPECT_EQ(cache.find(hash), bytes);
  cache.keep(hash, "a newer version's fill");
  EXPECT_EQ(cache.find(hash), "a newer version's fill");
  EXPECT_EQ(namesIn(dir), std::vector<std::string>{hash + ".pffill"});
  EXPECT_FALSE(cache.find("fedcba9876543210"));
  // Through the hooks a job gets.
  const auto store = cache.store();
  EXPECT_EQ(store.find(hash), "a newer version's fill");
  store.keep("fedcba9876543210", "b");
  EXPECT_EQ(cache.find("fedcba9876543210"), "b");
  fs::remove_all(dir.parent_path());
}

TEST(FillCache, ANameThatIsNoFillHashIsRefused) {
  const fs::path dir = scratch("names");
  const FillCache cache(dir / "fills");
  for (const char* bad : {"", "../../etc/passwd", "0123456789ABCDEF", "0123456789abcde", "0123456789abcdef0",
                          "0123456789abcde/", "0123456789abcd\n"}) {
    EXPECT_THROW(cache.find(bad), poreflow::engine::InputError) << bad;
    EXPECT_THROW(cache.keep(bad, "x"), poreflow::engine::InputError) << bad;
  }
  EXPECT_FALSE(fs::exists(dir));
}

TEST(FillCache, AFillThatCannotBeWrittenOrReadIsAnIoErrorAndLeavesNoTemporary) {
  const fs::path dir = scratch("unwritable");
  fs::create_directories(dir);
  std::ofstream(dir / "a-file") << "not a directory";
  const FillCache cache(dir / "a-file" / "fills");
  EXPECT_THROW(cache.keep("0123456789abcdef", "x"), poreflow::engine::IoError);
  // The kept name taken by a directory: the write's rename fails and its temporary is removed;
  // the read names the problem instead of saying "nothing kept".
  const FillCache blocked(dir / "fills");
  fs::create_directories(dir / "fills" / "0123456789abcdef.pffill" / "inside");
  EXPECT_THROW(blocked.keep("0123456789abcdef", "x"), poreflow::engine::IoError);
  EXPECT_EQ(namesIn(dir / "fills"), std::vector<std::string>{"0123456789abcdef.pffill"});
  EXPECT_THROW(blocked.find("0123456789abcdef"), poreflow::engine::IoError);
  fs::remove_all(dir);
}

TEST(FillCache, WritersOfOneFillAtOnceLeaveOneWholeFile) {
  const fs::path dir = scratch("race") / "fills";
  const FillCache cache(dir);
  const std::string hash = "00000000deadbeef";
  std::vector<std::string> versions;
  for (int k = 0; k < 8; ++k) versions.push_back(std::string(1 << 20, static_cast<char>('a' + k)));
  std::vector<std::thread> writers;
  for (const std::string& v : versions) writers.emplace_back([&cache, &hash, &v] { cache.keep(hash, v); });
  for (auto& w : writers) w.join();
  EXPECT_EQ(namesIn(dir), std::vector<std::string>{hash + ".pffill"});
  const auto kept = cache.find(hash);
  ASSERT_TRUE(kept);
  EXPECT_NE(std::find(versions.begin(), versions.end(), *kept), versions.end());
  fs::remove_all(dir.parent_path());
}
