#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "sterling/core/costmap_tiler.hpp"
#include "fixtures.hpp"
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

TEST(CostmapTiler, DenseLayoutCentresOverlappingSquaresOnFinerCells) {
  TilerParams p{64, 0.5, 16};
  const CostmapTiler dense(kSpec, p);
  EXPECT_TRUE(p.dense());
  EXPECT_EQ(dense.rows(), (640 - 64) / 16 + 1);  // 37 squares of 0.5 m every 0.125 m
  EXPECT_EQ(dense.cols(), 37);
  EXPECT_DOUBLE_EQ(dense.cellMetres(), 0.125);
  EXPECT_DOUBLE_EQ(dense.offsetMetres(), 0.1875);  // (0.5 - 0.125) / 2: the first whole square's centre cell
  const TerrainCostmap m = dense.assemble(TileBatch{}, {});
  double x, y;
  m.cellCentre(0, 0, x, y);  // the centre of the square [0, 64) px, as the first tiled patch
  EXPECT_DOUBLE_EQ(x, 4.75);
  EXPECT_DOUBLE_EQ(y, 2.25);
  m.cellCentre(4, 8, x, y);  // square at rows [64, 128), columns [128, 192) px: tiled cell (1, 2)
  EXPECT_DOUBLE_EQ(x, 4.25);
  EXPECT_DOUBLE_EQ(y, 1.25);
  EXPECT_DOUBLE_EQ(m.window_m, 0.5);
  // A stride of the patch size is tiling; others must divide the patch.
  EXPECT_FALSE((TilerParams{64, 0.5, 64}.dense()));
  EXPECT_EQ(CostmapTiler(kSpec, TilerParams{64, 0.5, 64}).rows(), 10);
  EXPECT_THROW(CostmapTiler(kSpec, TilerParams{64, 0.5, 48}), std::invalid_argument);
  EXPECT_THROW(CostmapTiler(kSpec, TilerParams{64, 0.5, 128}), std::invalid_argument);
  EXPECT_THROW(CostmapTiler(kSpec, TilerParams{64, 0.5, -16}), std::invalid_argument);
}

TEST(CostmapTiler, DenseTilesAreTheOverlappingSquares) {
  const CostmapTiler dense(kSpec, TilerParams{64, 0.5, 16});
  cv::Mat bev(640, 640, CV_8UC3);
  for (int r = 0; r < 640; ++r)
    for (int c = 0; c < 640; ++c) bev.at<cv::Vec3b>(r, c) = cv::Vec3b(0, static_cast<uint8_t>(r / 16), static_cast<uint8_t>(c / 16));
  cv::Mat valid(640, 640, CV_8UC1, cv::Scalar(255));
  const TileBatch b = dense.tile(bev, valid);
  ASSERT_EQ(b.count(), 37 * 37);
  const std::size_t plane = 64 * 64, k = 5 * 37 + 7;  // square (5, 7): rows from 80 px, columns from 112 px
  ASSERT_EQ(b.cells[k], static_cast<int>(k));
  EXPECT_EQ(b.chw[k * 3 * plane], 7);          // R = column / 16 at its top-left pixel
  EXPECT_EQ(b.chw[k * 3 * plane + plane], 5);  // G = row / 16
  EXPECT_EQ(b.chw[k * 3 * plane + plane + 63 * 64 + 63], 5 + 3);  // bottom-right pixel, 63 px further
  const std::vector<uint8_t> whole = dense.wholeImage(bev);
  ASSERT_EQ(whole.size(), 3 * 640 * 640u);
  EXPECT_EQ(whole[81 * 640 + 113], 7);              // R plane of pixel (81, 113)
  EXPECT_EQ(whole[640 * 640 + 81 * 640 + 113], 5);  // G plane
}

TEST(CostmapTiler, AssembleDenseSubsamplesTheModelOutputAndMasksUnseenSquares) {
  const CostmapTiler every32(kSpec, TilerParams{64, 0.5, 32});  // 19 x 19 cells of 0.25 m
  ASSERT_EQ(every32.rows(), 19);
  const int n = 37;  // the model's dense output at its 16 px stride
  std::vector<float> out(n * n);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) out[static_cast<std::size_t>(r) * n + c] = (r * 100 + c) / 10000.0f;
  cv::Mat valid(640, 640, CV_8UC1, cv::Scalar(255));
  valid.rowRange(0, 96).setTo(0);  // the far 96 px unseen: squares from row 0 (0/64 seen), 32 (0), 64 (32/64)
  const TerrainCostmap m = every32.assembleDense(out, n, n, 16, valid);
  EXPECT_EQ(m.cost[0], TerrainCostmap::kUnseen);
  EXPECT_EQ(m.cost[1 * 19], TerrainCostmap::kUnseen);
  EXPECT_FLOAT_EQ(m.cost[2 * 19 + 3], (4 * 100 + 6) / 10000.0f);  // half seen (= min_valid_fraction): kept
  EXPECT_FLOAT_EQ(m.cost[18 * 19 + 18], (36 * 100 + 36) / 10000.0f);
  double x, y;
  m.cellCentre(2, 3, x, y);  // square at 64 px down, 96 px across: centre 96 px / 128 px from the edges
  EXPECT_DOUBLE_EQ(x, 5.0 - 96 / 128.0);
  EXPECT_DOUBLE_EQ(y, 2.5 - 128 / 128.0);
  EXPECT_FLOAT_EQ(m.at(x, y), m.cost[2 * 19 + 3]);
  EXPECT_THROW(every32.assembleDense(out, n - 1, n, 16, valid), std::invalid_argument);
  EXPECT_THROW(every32.assembleDense(std::vector<float>(5), n, n, 16, valid), std::invalid_argument);
  EXPECT_THROW(every32.assembleDense(out, n, n, 64, valid), std::invalid_argument);  // 32 is not a multiple of 64
  EXPECT_THROW(every32.assembleDense(out, n, n, 16, cv::Mat(640, 640, CV_8UC3)), std::invalid_argument);
}

TEST(CostmapTiler, DenseCellsKeepTheGridLayoutOfCostGrid) {
  const CostmapTiler dense(kSpec, TilerParams{64, 0.5, 16});
  const TerrainCostmap m = sterling::test::everyCell(dense, [](int k) { return (k % 97) / 100.0f; });
  const OccupancyCells o = toOccupancy(m);
  const CostGrid g = CostGrid::fromCostmap(m, Pose2D{}, 0.0);
  EXPECT_DOUBLE_EQ(o.resolution, 0.125);
  EXPECT_NEAR(o.origin_x, 5.0 - 0.1875 - 37 * 0.125, 1e-12);  // = 0.1875: the near margin
  EXPECT_NEAR(o.origin_y, -2.5 + 0.1875, 1e-12);
  EXPECT_NEAR(g.origin.x, o.origin_x, 1e-12);
  for (const auto& q : {std::make_pair(1.3, -0.2), std::make_pair(4.7, 2.2), std::make_pair(0.25, -2.25)}) {
    const int ix = static_cast<int>(std::floor((q.first - o.origin_x) / o.resolution));
    const int iy = static_cast<int>(std::floor((q.second - o.origin_y) / o.resolution));
    EXPECT_EQ(o.data[static_cast<std::size_t>(iy) * o.width + ix],
              static_cast<int8_t>(std::lround(100 * m.at(q.first, q.second))));
    EXPECT_FLOAT_EQ(g.at(q.first, q.second), m.at(q.first, q.second));
  }
  EXPECT_EQ(m.at(0.1, 0.0), TerrainCostmap::kUnseen);  // inside the near margin no square is centred
}

TEST(CostmapTiler, DenseModeOnlyWhereTheModelCanGiveIt) {
  std::string why;
  EXPECT_EQ(tilerParamsFor(TilerParams{64, 0.5, 16}, 16, why).stride(), 16);
  EXPECT_TRUE(why.empty());
  EXPECT_EQ(tilerParamsFor(TilerParams{64, 0.5, 32}, 16, why).stride(), 32);
  EXPECT_EQ(tilerParamsFor(TilerParams{64, 0.5, 16}, 0, why).stride(), 64);  // no dense mode: tiling
  EXPECT_NE(why.find("no dense mode"), std::string::npos) << why;
  EXPECT_EQ(tilerParamsFor(TilerParams{64, 0.5, 8}, 16, why).stride(), 64);
  EXPECT_NE(why.find("not a multiple"), std::string::npos) << why;
  EXPECT_EQ(tilerParamsFor(TilerParams{64, 0.7, 0}, 0, why).min_valid_fraction, 0.7);  // tiling needs nothing
  EXPECT_TRUE(why.empty());
}

// ~costmap/stride_px is set before the model is known: one that does not divide this model's patch
// is refused with its value and the patch (the costmap tiles), not thrown on every frame.
TEST(CostmapTiler, StrideThatDoesNotDivideTheModelsPatchFallsBackToTiling) {
  std::string why;
  TilerParams want;
  want.stride_px = 24;
  want.patch_px = 64;
  const TilerParams p = tilerParamsFor(want, 16, why);
  EXPECT_EQ(p.stride(), 64);
  EXPECT_NO_THROW(p.validate());
  EXPECT_NE(why.find("stride_px 24 does not divide the model's patch of 64 px"), std::string::npos) << why;
  want.stride_px = 128;  // larger than the patch
  EXPECT_EQ(tilerParamsFor(want, 16, why).stride(), 64);
  EXPECT_NE(why.find("stride_px 128"), std::string::npos) << why;
  want.stride_px = 32;  // divides it and is a multiple of the dense stride: used
  EXPECT_EQ(tilerParamsFor(want, 16, why).stride(), 32);
  EXPECT_TRUE(why.empty()) << why;
}

TEST(CostmapTiler, ABevOfAnotherScaleThanTheModelsPatchesIsRefused) {
  std::string why;
  EXPECT_TRUE(bevMatchesModelResolution(128.0, 128.0, why));
  EXPECT_TRUE(bevMatchesModelResolution(128.0 * (1 + 1e-7), 128.0, why));
  EXPECT_TRUE(why.empty());
  EXPECT_FALSE(bevMatchesModelResolution(100.0, 128.0, why));
  EXPECT_EQ(why, "the BEV has 100.000 px/m but the model expects 128.000 px/m");
  EXPECT_FALSE(bevMatchesModelResolution(std::nan(""), 128.0, why));
  EXPECT_FALSE(bevMatchesModelResolution(128.0, std::numeric_limits<double>::infinity(), why));
}
