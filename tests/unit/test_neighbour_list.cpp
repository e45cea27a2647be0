// The Verlet list against brute force, with periodic and open axes.
#include <gtest/gtest.h>

#include <set>

#include "engine/core/NeighbourList.hpp"
#include "engine/core/Rng.hpp"

using namespace poreflow::engine;

namespace {

struct Cloud {
  std::vector<double> x, y, z, r;
};

Cloud randomCloud(std::size_t n, const Box& box, std::uint64_t seed, double rmin, double rmax) {
  Rng rng(seed);
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.x.push_back(rng.uniform(box.lo_m.x(), box.hi_m.x()));
    c.y.push_back(rng.uniform(box.lo_m.y(), box.hi_m.y()));
    // some particles outside the box along the open z axis, to exercise clamping
    c.z.push_back(rng.uniform(box.lo_m.z() - 0.2, box.hi_m.z() + 0.2));
    c.r.push_back(rng.uniform(rmin, rmax));
  }
  return c;
}

std::set<std::pair<std::size_t, std::size_t>> bruteForce(const Cloud& c, const Box& box, double skin) {
  std::set<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    for (std::size_t j = i + 1; j < c.x.size(); ++j) {
      double d[3] = {c.x[i] - c.x[j], c.y[i] - c.y[j], c.z[i] - c.z[j]};
      for (int a = 0; a < 3; ++a)
        if (box.periodic(a)) d[a] -= box.length(a) * std::round(d[a] / box.length(a));
      const double cut = c.r[i] + c.r[j] + skin;
      if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut) pairs.insert({i, j});
    }
  return pairs;
}

class NeighbourListThreads : public ::testing::TestWithParam<int> {};

}  // namespace

TEST_P(NeighbourListThreads, MatchesBruteForce) {
  Box box;
  box.lo_m = Vec3(0, 0, 0);
  box.hi_m = Vec3(1.0, 0.6, 1.0);
  box.boundary = {Boundary::Walls, Boundary::Periodic, Boundary::Open};
  const Cloud c = randomCloud(1500, box, 7, 0.01, 0.03);
  ThreadPool pool(GetParam());
  NeighbourList list;
  const double skin = 0.01;
  list.build(c.x.data(), c.y.data(), c.z.data(), c.r.data(), c.x.size(), box, skin, pool);
  std::set<std::pair<std::size_t, std::size_t>> found;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    for (PairIndex k = list.rowStart()[i]; k < list.rowStart()[i + 1]; ++k) {
      const std::size_t j = list.neighbours()[k];
      EXPECT_GT(j, i);
      EXPECT_TRUE(found.insert({i, j}).second) << "pair listed twice";
    }
  EXPECT_EQ(found, bruteForce(c, box, skin));
  EXPECT_GT(found.size(), 100u);  // the test is not vacuous
  // The transposed index lists each pair once under its second particle.
  std::size_t seen = 0;
  for (std::size_t j = 0; j < c.x.size(); ++j)
    for (PairIndex m = list.transposedStart()[j]; m < list.transposedStart()[j + 1]; ++m) {
      EXPECT_EQ(list.neighbours()[list.transposedPairs()[m]], j);
      ++seen;
    }
  EXPECT_EQ(seen, found.size());
}

INSTANTIATE_TEST_SUITE_P(Threads, NeighbourListThreads, ::testing::Values(1, 2, 3));

TEST(NeighbourList, SmallPeriodicGridFindsEachPairOnce) {
  // Two cells along the periodic axis: the wrapped stencil must not double-count.
  Box box;
  box.hi_m = Vec3(1.0, 0.25, 1.0);
  box.boundary = {Boundary::Open, Boundary::Periodic, Boundary::Open};
  const Cloud c = randomCloud(400, box, 3, 0.02, 0.03);
  ThreadPool pool(1);
  NeighbourList list;
  list.build(c.x.data(), c.y.data(), c.z.data(), c.r.data(), c.x.size(), box, 0.005, pool);
  EXPECT_EQ(list.pairCount(), bruteForce(c, box, 0.005).size());
}

TEST(NeighbourList, ASparseHugeBoxKeepsCellsForItsParticlesOnly) {
  // A 4 m box with clusters of 0.3 mm spheres: some 2e12 cells of a sphere's size, of which the
  // grid may keep offsets only for the occupied ones (a dense grid would need 16 TB). Periodic
  // along x so that the wrapped stencil of a sparse grid is exercised too.
  Box box;
  box.lo_m = Vec3(-2, -2, -2);
  box.hi_m = Vec3(2, 2, 2);
  box.boundary = {Boundary::Periodic, Boundary::Open, Boundary::Walls};
  Cloud c;
  Rng rng(11);
  const Vec3 centres[] = {Vec3(-1.9995, 0, 0), Vec3(1.9995, 0, 0), Vec3(0.3, -1.2, 1.7), Vec3(0, 0, -2.3)};
  for (const Vec3& o : centres)
    for (int k = 0; k < 150; ++k) {
      c.x.push_back(o.x() + rng.uniform(-2e-3, 2e-3));
      c.y.push_back(o.y() + rng.uniform(-2e-3, 2e-3));
      c.z.push_back(o.z() + rng.uniform(-2e-3, 2e-3));
      c.r.push_back(rng.uniform(1.2e-4, 1.5e-4));
    }
  for (auto& x : c.x) {  // wrapped into the periodic box, as the simulation keeps them
    if (x >= 2.0) x -= 4.0;
    else if (x < -2.0) x += 4.0;
  }
  ThreadPool pool(2);
  NeighbourList list;
  list.build(c.x.data(), c.y.data(), c.z.data(), c.r.data(), c.x.size(), box, 6e-5, pool);
  EXPECT_LE(list.grid().storedCells(), c.x.size());
  EXPECT_GT(list.grid().cells(0) * list.grid().cells(1) * list.grid().cells(2), std::int64_t{1} << 40);
  const auto expected = bruteForce(c, box, 6e-5);
  EXPECT_EQ(list.pairCount(), expected.size());
  std::set<std::pair<std::size_t, std::size_t>> found;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    for (PairIndex k = list.rowStart()[i]; k < list.rowStart()[i + 1]; ++k) found.insert({i, list.neighbours()[k]});
  EXPECT_EQ(found, expected);
  // Pairs across the periodic face (x near -2 with x near +2) are among them.
  bool across = false;
  for (const auto& [i, j] : found) across |= std::abs(c.x[i] - c.x[j]) > 1.0;
  EXPECT_TRUE(across);
}

TEST(NeighbourList, TheCellOrderIsStableByCellOnDenseAndSparseGrids) {
  // The spatial sort must be the same order whichever storage the grid picks: by cell key, then
  // by index. The sparse grid is reached by a box with many cells per particle.
  for (const double side_m : {0.02, 50.0}) {
    Box box;
    box.hi_m = Vec3(side_m, side_m, side_m);
    Cloud c = randomCloud(300, box, 5, 1e-4, 1e-4);
    NeighbourList list;
    const auto order = list.cellOrder(box, 1e-3, c.x.data(), c.y.data(), c.z.data(), c.x.size());
    ASSERT_EQ(order.size(), c.x.size());
    const auto& key = list.grid().cellOfParticle();
    for (std::size_t k = 1; k < order.size(); ++k) {
      const auto a = order[k - 1], b = order[k];
      EXPECT_TRUE(key[a] < key[b] || (key[a] == key[b] && a < b)) << "side " << side_m << " at " << k;
    }
    EXPECT_EQ(std::set<ParticleIndex>(order.begin(), order.end()).size(), order.size());
    if (side_m > 1.0) {
      EXPECT_LE(list.grid().storedCells(), c.x.size());
    }
  }
}
