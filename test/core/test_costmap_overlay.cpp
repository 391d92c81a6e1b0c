#include <gtest/gtest.h>

#include "sterling/core/costmap_overlay.hpp"
#include "fixtures.hpp"

#include <opencv2/imgproc.hpp>

using namespace sterling::core;

namespace {
const BevSpec kSpec{128.0, 0.0, 5.0, 2.5};  // 640 x 640 px
}

TEST(CostmapOverlay, CheapBlueExpensiveRedUnseenGreyWhereTheCellsLie) {
  const CostmapTiler dense(kSpec, TilerParams{64, 0.5, 16});
  const int unseen = 20 * dense.cols() + 5;
  const TerrainCostmap m = sterling::test::everyCell(dense, [&](int k) {  // left half cheap, right half expensive
    return k == unseen ? TerrainCostmap::kUnseen : (k % dense.cols() < 18 ? 0.0f : 1.0f);
  });
  const cv::Mat bev(640, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  const cv::Mat out = costmapOverlay(bev, true, m, "fitted: a>b");
  ASSERT_EQ(out.size(), bev.size());
  ASSERT_EQ(out.type(), CV_8UC3);
  const cv::Vec3b cheap = out.at<cv::Vec3b>(300, 100), dear = out.at<cv::Vec3b>(300, 540);
  EXPECT_GT(cheap[0], cheap[2]);  // BGR: blue dominates
  EXPECT_GT(dear[2], dear[0]);    // red dominates
  // The dense grid's margin (24 px) and the unseen cell are grey.
  EXPECT_EQ(out.at<cv::Vec3b>(630, 300), cv::Vec3b(60, 60, 60));
  EXPECT_EQ(out.at<cv::Vec3b>(24 + 20 * 16 + 8, 24 + 5 * 16 + 8), cv::Vec3b(60, 60, 60));
  // The legend is drawn at the top-left, wrapped: a long order takes more than one line.
  std::string longer = "runtime: ";
  for (int i = 0; i < 30; ++i) longer += "terrain_" + std::to_string(i) + (i < 29 ? ">" : "");
  const cv::Mat two = costmapOverlay(bev, true, m, longer);
  cv::Mat diff;
  cv::absdiff(two.rowRange(22, 38), out.rowRange(22, 38), diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1)), 0) << "a second legend line";
  // An RGB input gives the same picture as its BGR twin.
  cv::Mat rgb;
  cv::cvtColor(bev, rgb, cv::COLOR_BGR2RGB);
  cv::absdiff(costmapOverlay(rgb, false, m, "fitted: a>b"), out, diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
}

TEST(CostmapOverlay, NovelCellsAreMagentaWithACrossWhateverTheirCost) {
  const CostmapTiler tiled(kSpec, TilerParams{64, 0.5, 0});  // 10 x 10 cells of 64 px
  TerrainCostmap m = sterling::test::everyCell(tiled, [](int) { return 1.0f; });
  m.novel.assign(m.cost.size(), 0);
  m.novel[3 * m.cols + 4] = 1;  // costed 1.0 like its neighbours, but novel
  const cv::Mat bev(640, 640, CV_8UC3, cv::Scalar(128, 128, 128));
  const cv::Mat out = costmapOverlay(bev, true, m, "fitted: a>b");
  const cv::Vec3b novel = out.at<cv::Vec3b>(3 * 64 + 20, 4 * 64 + 40), known = out.at<cv::Vec3b>(3 * 64 + 20, 5 * 64 + 40);
  EXPECT_GT(novel[0], 150);  // magenta: blue and red high, green low
  EXPECT_GT(novel[2], 150);
  EXPECT_LT(novel[1], 80);
  EXPECT_LT(known[0], 100);  // the expensive known cell stays red
  EXPECT_EQ(out.at<cv::Vec3b>(3 * 64 + 10, 4 * 64 + 10), cv::Vec3b(255, 255, 255)) << "the cross's diagonal";
  // Without flags the same map draws no magenta.
  m.novel.clear();
  const cv::Vec3b plain = costmapOverlay(bev, true, m, "fitted: a>b").at<cv::Vec3b>(3 * 64 + 20, 4 * 64 + 40);
  EXPECT_EQ(plain, known);
}
