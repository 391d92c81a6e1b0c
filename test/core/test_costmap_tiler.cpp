#include <gtest/gtest.h>

#include <cmath>

#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/terrain_history.hpp"

using namespace sterling::core;

namespace {
const BevSpec kSpec{128.0, 0.0, 5.0, 2.5};  // 640 x 640 px -> 10 x 10 cells of 0.5 m
}

TEST(CostmapTiler, CellsAndGeometry) {
  const CostmapTiler tiler(kSpec, TilerParams{64, 0.5});
  EXPECT_EQ(tiler.rows(), 10);
  EXPECT_EQ(tiler.cols(), 10);
  EXPECT_DOUBLE_EQ(tiler.cellMetres(), 0.5);
  EXPECT_THROW(CostmapTiler(BevSpec{128.0, 0.0, 4.9, 2.5}, TilerParams{64, 0.5}), std::invalid_argument);
  EXPECT_THROW(CostmapTiler(kSpec, TilerParams{64, 1.5}), std::invalid_argument);
}

TEST(CostmapTiler, TilesValidCellsAsRgbPlanesAndSkipsUnseenOnes) {
  const CostmapTiler tiler(kSpec, TilerParams{64, 0.5});
  cv::Mat bev(640, 640, CV_8UC3, cv::Scalar(10, 20, 30));  // BGR
  bev(cv::Rect(64 * 3, 64 * 2, 64, 64)).setTo(cv::Scalar(1, 2, 3));  // cell (2, 3)
  cv::Mat valid(640, 640, CV_8UC1, cv::Scalar(255));
  valid.rowRange(0, 64).setTo(0);                          // row 0 unseen
  valid(cv::Rect(0, 64, 40, 64)).setTo(0);                 // cell (1, 0): 24/64 of columns seen -> skipped
  valid(cv::Rect(64, 64, 20, 64)).setTo(0);                // cell (1, 1): 44/64 seen -> kept
  const TileBatch b = tiler.tile(bev, valid);
  EXPECT_EQ(b.count(), 100 - 10 - 1);
  EXPECT_EQ(b.chw.size(), static_cast<std::size_t>(b.count()) * 3 * 64 * 64);
  EXPECT_EQ(b.cells.front(), 11);  // (1, 1)
  const auto it = std::find(b.cells.begin(), b.cells.end(), 2 * 10 + 3);
  ASSERT_NE(it, b.cells.end());
  const std::size_t k = static_cast<std::size_t>(it - b.cells.begin()), plane = 64 * 64;
  EXPECT_EQ(b.chw[k * 3 * plane], 3);              // R plane first (input was BGR)
  EXPECT_EQ(b.chw[k * 3 * plane + plane], 2);      // G
  EXPECT_EQ(b.chw[k * 3 * plane + 2 * plane], 1);  // B
  EXPECT_EQ(tiler.tile(bev, valid, false).chw[k * 3 * plane], 1);  // already RGB: unchanged
  EXPECT_THROW(tiler.tile(cv::Mat(10, 10, CV_8UC3), valid), std::invalid_argument);
  EXPECT_THROW(tiler.tile(bev, cv::Mat(640, 640, CV_8UC3)), std::invalid_argument);
}

TEST(CostmapTiler, AssembledCostmapAnswersByPosition) {
  const CostmapTiler tiler(kSpec, TilerParams{64, 0.5});
  cv::Mat bev(640, 640, CV_8UC3, cv::Scalar::all(0));
  cv::Mat valid(640, 640, CV_8UC1, cv::Scalar(255));
  valid.rowRange(576, 640).setTo(0);  // nearest row (x in [0, 0.5] m) unseen
  const TileBatch b = tiler.tile(bev, valid);
  std::vector<float> costs(b.cells.size());
  for (std::size_t i = 0; i < costs.size(); ++i) costs[i] = static_cast<float>(b.cells[i] % 10) / 10.0f;
  const TerrainCostmap m = tiler.assemble(b, costs);
  // Cell column c covers y in [2.5 - 0.5 (c + 1), 2.5 - 0.5 c].
  EXPECT_FLOAT_EQ(m.at(2.0, 2.4), 0.0f);   // column 0 (leftmost)
  EXPECT_FLOAT_EQ(m.at(2.0, -2.4), 0.9f);  // column 9
  EXPECT_FLOAT_EQ(m.at(2.0, 0.1), 0.4f);   // column 4
  EXPECT_EQ(m.at(0.2, 0.0), TerrainCostmap::kUnseen);  // unseen row
  EXPECT_EQ(m.at(6.0, 0.0), TerrainCostmap::kUnseen);  // beyond the BEV
  EXPECT_EQ(m.at(2.0, 3.0), TerrainCostmap::kUnseen);
  double x, y;
  m.cellCentre(0, 0, x, y);
  EXPECT_DOUBLE_EQ(x, 4.75);
  EXPECT_DOUBLE_EQ(y, 2.25);
  EXPECT_THROW(tiler.assemble(b, std::vector<float>(3)), std::invalid_argument);
}

TEST(CostmapTiler, OccupancyCellsUseTheGridLayoutOfCostGrid) {
  BevSpec bev{128.0, 0.0, 2.0, 1.0};  // 2 m x 2 m -> 4 x 4 cells of 0.5 m
  CostmapTiler tiler(bev, TilerParams{64, 0.5});
  TileBatch b;
  std::vector<float> costs;
  for (int k = 0; k < tiler.rows() * tiler.cols(); ++k) {
    b.cells.push_back(k);
    costs.push_back(k / 100.0f);
  }
  const TerrainCostmap m = tiler.assemble(b, costs);
  const OccupancyCells o = toOccupancy(m);
  const CostGrid g = CostGrid::fromCostmap(m, Pose2D{}, 0.0);
  ASSERT_EQ(o.width, g.width);
  ASSERT_EQ(o.height, g.height);
  EXPECT_NEAR(o.origin_x, g.origin.x, 1e-12);
  EXPECT_NEAR(o.origin_y, g.origin.y, 1e-12);
  for (std::size_t k = 0; k < o.data.size(); ++k) EXPECT_EQ(o.data[k], static_cast<int8_t>(std::lround(100 * g.cost[k])));
  // A base_link point reads the same cost from the costmap and from the occupancy cells.
  const double x = 1.3, y = -0.2;
  const int ix = static_cast<int>(std::floor((x - o.origin_x) / o.resolution));
  const int iy = static_cast<int>(std::floor((y - o.origin_y) / o.resolution));
  EXPECT_EQ(o.data[static_cast<std::size_t>(iy) * o.width + ix], static_cast<int8_t>(std::lround(100 * m.at(x, y))));
}

TEST(CostmapTiler, InvalidModelOutputsBecomeUnseen) {
  std::vector<float> c{0.0f, 0.5f, 1.0f, 1.5f, -0.1f, std::nanf(""), 6.0f, INFINITY};
  EXPECT_EQ(markInvalidCostsUnseen(c), 5);
  EXPECT_EQ(c[1], 0.5f);
  EXPECT_EQ(c[3], TerrainCostmap::kUnseen);
  EXPECT_EQ(c[5], TerrainCostmap::kUnseen);
}

TEST(CostmapTiler, AssembleRefusesCellsThatAreNotItsOwn) {
  // Found by fuzzing: a batch with cell indices from another tiler wrote past the costmap (heap overflow).
  const CostmapTiler tiler(kSpec, TilerParams{64, 0.5});  // 10 x 10 cells
  TileBatch batch;
  batch.cells = {0, 99, 100};
  EXPECT_THROW(tiler.assemble(batch, {0.1f, 0.2f, 0.3f}), std::invalid_argument);
  batch.cells = {-1};
  EXPECT_THROW(tiler.assemble(batch, {0.1f}), std::invalid_argument);
  batch.cells = {0, 99};
  const TerrainCostmap m = tiler.assemble(batch, {0.1f, 0.2f});
  EXPECT_EQ(m.cost[99], 0.2f);
}
