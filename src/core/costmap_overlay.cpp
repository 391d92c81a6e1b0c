#include "sterling/core/costmap_overlay.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <vector>

namespace sterling {
namespace core {

cv::Mat costmapOverlay(const cv::Mat& bev, bool bgr, const TerrainCostmap& m, const std::string& legend) {
  cv::Mat cost(m.rows, m.cols, CV_8UC1), seen(m.rows, m.cols, CV_8UC1);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) {
      const float v = m.cost[static_cast<std::size_t>(r) * m.cols + c];
      cost.at<uint8_t>(r, c) = v >= 0.0f ? static_cast<uint8_t>(std::lround(255.0f * v)) : 0;
      seen.at<uint8_t>(r, c) = v >= 0.0f ? 255 : 0;
    }
  // The cells cover the BEV but for a margin of `offset` px (dense grids centre a cell on each whole
  // square, so none lies within half a patch of the border).
  const double res = m.bev.resolution;
  const int off = static_cast<int>(std::lround(m.offset_m * res)), cell = static_cast<int>(std::lround(m.cell_m * res));
  const cv::Rect roi(off, off, m.cols * cell, m.rows * cell);
  cv::Mat big(bev.size(), CV_8UC1, cv::Scalar(0)), seen_big(bev.size(), CV_8UC1, cv::Scalar(0)), colour, image;
  if (m.rows > 0 && m.cols > 0 && (roi & cv::Rect(0, 0, bev.cols, bev.rows)) == roi) {
    cv::resize(cost, big(roi), roi.size(), 0, 0, cv::INTER_NEAREST);
    cv::resize(seen, seen_big(roi), roi.size(), 0, 0, cv::INTER_NEAREST);
  }
  cv::applyColorMap(big, colour, cv::COLORMAP_JET);  // blue = cheap, red = expensive
  if (bgr) image = bev; else cv::cvtColor(bev, image, cv::COLOR_RGB2BGR);
  cv::Mat out;
  cv::addWeighted(image, 0.5, colour, 0.5, 0.0, out);
  out.setTo(cv::Scalar(60, 60, 60), seen_big == 0);
  // Novel terrain is drawn apart from the colour scale: magenta with a cross, so that a novel cell
  // costed as the worst tier is not read as a known expensive terrain.
  if (!m.novel.empty() && (roi & cv::Rect(0, 0, bev.cols, bev.rows)) == roi)
    for (int r = 0; r < m.rows; ++r)
      for (int c = 0; c < m.cols; ++c) {
        if (!m.isNovel(r, c) || m.cost[static_cast<std::size_t>(r) * m.cols + c] < 0.0f) continue;
        const cv::Rect box(off + c * cell, off + r * cell, cell, cell);
        cv::Mat patch = out(box);
        cv::addWeighted(patch, 0.4, cv::Mat(patch.size(), patch.type(), cv::Scalar(255, 0, 255)), 0.6, 0.0, patch);
        cv::line(out, box.tl(), box.br() - cv::Point(1, 1), cv::Scalar(255, 255, 255), 1);
        cv::line(out, cv::Point(box.x + box.width - 1, box.y), cv::Point(box.x, box.y + box.height - 1),
                 cv::Scalar(255, 255, 255), 1);
      }
  std::vector<std::string> lines{""};
  std::size_t from = 0;
  while (from < legend.size()) {
    const std::size_t gt = legend.find_first_of(">|", from);
    const std::string piece = legend.substr(from, gt == std::string::npos ? std::string::npos : gt + 1 - from);
    int base = 0;
    if (!lines.back().empty() &&
        cv::getTextSize(lines.back() + piece, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &base).width > out.cols - 12)
      lines.emplace_back();
    lines.back() += piece;
    from = gt == std::string::npos ? legend.size() : gt + 1;
  }
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const cv::Point at(6, 16 + 16 * static_cast<int>(i));
    cv::putText(out, lines[i], at, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(out, lines[i], at, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace core
}  // namespace sterling
