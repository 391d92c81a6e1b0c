// The costmap picture people look at (the costmap nodelet's costmap/image, rviz): the BEV blended
// with the costs (blue cheap, red expensive), unseen cells grey, novel terrain magenta with a cross
// (whatever its cost), and a legend line saying whose
// preference order the costs follow. ROS-free.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "sterling/core/costmap_tiler.hpp"

namespace sterling {
namespace core {

/// BGR image of the BEV's size. `bev` is CV_8UC3 (`bgr` false when it is RGB); the cells are drawn
/// where they lie (a dense grid leaves its margin of `offset_m` grey); `legend` is wrapped after a
/// '>' or '|' where a line would leave the image.
cv::Mat costmapOverlay(const cv::Mat& bev, bool bgr, const TerrainCostmap& map, const std::string& legend);

}  // namespace core
}  // namespace sterling
