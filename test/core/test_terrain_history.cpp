#include <gtest/gtest.h>

#include <cmath>

#include "sterling/core/terrain_history.hpp"

using namespace sterling::core;

namespace {
const BevSpec kSpec{128.0, 0.0, 5.0, 2.5};  // 10 x 10 cells of 0.5 m

// A costmap whose cell (row, col) costs (row * 10 + col) / 100, cell (9, *) unseen.
TerrainCostmap numberedCostmap() {
  TerrainCostmap m;
  m.bev = kSpec;
  m.rows = m.cols = 10;
  m.cell_m = 0.5;
  for (int r = 0; r < 10; ++r)
    for (int c = 0; c < 10; ++c) m.cost.push_back(r == 9 ? TerrainCostmap::kUnseen : (r * 10 + c) / 100.0f);
  return m;
}
}  // namespace

TEST(CostGrid, SameCellsAsTheCostmapAtTheBasePose) {
  const TerrainCostmap m = numberedCostmap();
  const CostGrid g = CostGrid::fromCostmap(m, Pose2D{0, 0, 0}, 1.0);
  for (double x : {1.1, 2.6, 4.9})
    for (double y : {-2.4, -0.1, 0.3, 2.4}) EXPECT_FLOAT_EQ(g.at(x, y), m.at(x, y)) << x << " " << y;
  EXPECT_LT(g.at(-0.1, 0.0), 0.0f);  // behind the BEV
  EXPECT_LT(g.at(0.2, 0.0), 0.0f);   // unseen row
  EXPECT_LT(g.at(3.0, 2.6), 0.0f);   // beside it
}

TEST(CostGrid, MovesWithTheBasePose) {
  const TerrainCostmap m = numberedCostmap();
  const Pose2D base{10.0, -3.0, M_PI / 2};  // at (10, -3) facing +y
  const CostGrid g = CostGrid::fromCostmap(m, base, 1.0);
  // base_link point (3.2, -1.3) is odom (10 + 1.3, -3 + 3.2)
  EXPECT_FLOAT_EQ(g.at(11.3, 0.2), m.at(3.2, -1.3));
  EXPECT_FLOAT_EQ(g.at(8.9, 1.6), m.at(4.6, 1.1));
}

TEST(TerrainHistory, NewestSeenGridWinsAndOldGridsExpire) {
  TerrainHistory h(TerrainHistoryParams{2.0, 50});
  EXPECT_LT(h.at(1.0, 0.0), 0.0);
  TerrainCostmap a = numberedCostmap(), b = numberedCostmap();
  for (float& c : b.cost)
    if (c >= 0.0f) c = 0.99f;
  h.add(CostGrid::fromCostmap(a, Pose2D{0, 0, 0}, 10.0));
  h.add(CostGrid::fromCostmap(b, Pose2D{2.0, 0, 0}, 10.5));  // the robot moved 2 m forward
  EXPECT_FLOAT_EQ(h.at(3.0, 0.1), 0.99f);                     // seen by both: the newest
  EXPECT_FLOAT_EQ(h.at(1.2, 0.1), a.at(1.2, 0.1));            // behind the new view: the old grid
  EXPECT_LT(h.at(-1.0, 0.0), 0.0);                            // never seen
  h.add(CostGrid::fromCostmap(b, Pose2D{2.0, 0, 0}, 12.6));   // 2.6 s later: the first grid expired
  EXPECT_EQ(h.size(), 1u);
  EXPECT_LT(h.at(1.2, 0.1), 0.0);
  h.add(CostGrid::fromCostmap(a, Pose2D{0, 0, 0}, 3.0));      // time went back: memory cleared
  EXPECT_EQ(h.size(), 1u);
  EXPECT_FLOAT_EQ(h.at(1.2, 0.1), a.at(1.2, 0.1));
}

TEST(TerrainHistory, ZeroAgeKeepsOnlyTheNewestAndBadGridsAreRefused) {
  TerrainHistory h(TerrainHistoryParams{0.0, 50});
  const TerrainCostmap a = numberedCostmap();
  h.add(CostGrid::fromCostmap(a, Pose2D{0, 0, 0}, 1.0));
  h.add(CostGrid::fromCostmap(a, Pose2D{1, 0, 0}, 1.1));
  EXPECT_EQ(h.size(), 1u);
  CostGrid bad = CostGrid::fromCostmap(a, Pose2D{0, 0, 0}, 1.2);
  bad.cost.pop_back();
  EXPECT_THROW(h.add(bad), std::invalid_argument);
  bad = CostGrid::fromCostmap(a, Pose2D{0, 0, 0}, 1.2);
  bad.resolution = 0.0;
  EXPECT_THROW(h.add(bad), std::invalid_argument);
  EXPECT_THROW(TerrainHistory(TerrainHistoryParams{-1.0, 5}), std::invalid_argument);
  EXPECT_THROW(TerrainHistory(TerrainHistoryParams{1.0, 0}), std::invalid_argument);
}
