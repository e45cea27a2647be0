// ContactState: the contact history follows the particles through re-sorting, removal and
// rebuilds of the neighbour list (pairs keyed by particle ids while the list changes).
#include <gtest/gtest.h>

#include "engine/core/ContactState.hpp"

using namespace poreflow::engine;

TEST(ContactState, PairHistorySurvivesARebuildKeyedById) {
  Box box;
  box.hi_m = Vec3(1, 1, 1);
  std::vector<double> x = {0.5, 0.52, 0.9}, y = {0.5, 0.5, 0.9}, z = {0.5, 0.5, 0.9}, r = {0.011, 0.011, 0.01};
  ThreadPool pool(1);
  NeighbourList list;
  list.build(x.data(), y.data(), z.data(), r.data(), 3, box, 0.01, pool);
  ASSERT_EQ(list.pairCount(), 1u);
  ContactState contacts(0, 3);
  const std::vector<ParticleId> ids = {10, 20, 30};
  contacts.attachPairs(list, ids);
  contacts.pairs()[0] = Vec3(1, 2, 3);
  contacts.detachPairs(list, ids);
  EXPECT_FALSE(contacts.pairsAttached());
  const auto keyed = contacts.keyedPairs(list, ids);
  ASSERT_EQ(keyed.size(), 1u);
  EXPECT_EQ(keyed[0].key, pairKey(10, 20));
  contacts.detachPairs(list, ids);  // a second detach keeps what the first kept
  EXPECT_EQ(contacts.keyedPairs(list, ids).size(), 1u);
  // Rebuilt with the two particles swapped in memory: the history is seen from the other side.
  std::swap(x[0], x[1]);
  const std::vector<ParticleId> swapped = {20, 10, 30};
  list.build(x.data(), y.data(), z.data(), r.data(), 3, box, 0.01, pool);
  contacts.attachPairs(list, swapped);
  ASSERT_EQ(contacts.pairs().size(), 1u);
  EXPECT_EQ(contacts.pairs()[0], Vec3(-1, -2, -3));
  // Keyed again from the attached side, it is the same entry as before.
  const auto again = contacts.keyedPairs(list, swapped);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].key, keyed[0].key);
  EXPECT_EQ(again[0].delta_t_m, keyed[0].delta_t_m);
}

TEST(ContactState, WallAndFrameHistoryFollowPermuteAndCompact) {
  ContactState contacts(2);
  for (int i = 0; i < 3; ++i) contacts.addParticle();
  contacts.setFrame(true);
  contacts.addParticle();  // added with a frame: it gets empty slots too
  ASSERT_EQ(contacts.particleCount(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t w = 0; w < 2; ++w) contacts.wall(i, w) = Vec3(double(i), double(w), 1.0);
    contacts.frame(i)[1].part = static_cast<std::uint32_t>(10 + i);
  }
  EXPECT_EQ(contacts.frameContactCount(3), 1);
  contacts.permute({2, 0, 3, 1});
  const double after_permute[4] = {2, 0, 3, 1};
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(contacts.wall(k, 1), Vec3(after_permute[k], 1.0, 1.0)) << k;
    EXPECT_EQ(contacts.frame(k)[1].part, 10 + after_permute[k]) << k;
  }
  contacts.compact({1, 0, 0, 1});  // keeps old 2 and old 1
  ASSERT_EQ(contacts.particleCount(), 2u);
  EXPECT_EQ(contacts.wall(0, 0), Vec3(2, 0, 1));
  EXPECT_EQ(contacts.wall(1, 1), Vec3(1, 1, 1));
  EXPECT_EQ(contacts.frame(1)[1].part, 11u);
  contacts.setFrame(false);
  EXPECT_EQ(contacts.frameContactCount(0), 0);
  contacts.permute({1, 0});  // without a frame only the walls move
  EXPECT_EQ(contacts.wall(0, 0), Vec3(1, 0, 1));
}
