#include "sterling/core/costmap_tiler.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace sterling {
namespace core {

bool TerrainCostmap::contains(double x, double y) const {
  const double r = (bev.x_max - x) / cell_m, c = (bev.half_width - y) / cell_m;
  return r >= 0.0 && c >= 0.0 && r < rows && c < cols;
}

float TerrainCostmap::at(double x, double y) const {
  if (!contains(x, y)) return kUnseen;
  const int r = static_cast<int>((bev.x_max - x) / cell_m), c = static_cast<int>((bev.half_width - y) / cell_m);
  return cost[static_cast<std::size_t>(r) * cols + c];
}

void TerrainCostmap::cellCentre(int row, int col, double& x, double& y) const {
  x = bev.x_max - (row + 0.5) * cell_m;
  y = bev.half_width - (col + 0.5) * cell_m;
}

void TilerParams::validate() const {
  if (patch_px < 2 || patch_px > 1024) throw std::invalid_argument("TilerParams.patch_px must be in [2, 1024]");
  if (!(min_valid_fraction >= 0.0 && min_valid_fraction <= 1.0))
    throw std::invalid_argument("TilerParams.min_valid_fraction must be in [0, 1]");
}

CostmapTiler::CostmapTiler(const BevSpec& bev, const TilerParams& params) : bev_(bev), params_(params) {
  bev_.validate();
  params_.validate();
  rows_ = bev_.height() / params_.patch_px;
  cols_ = bev_.width() / params_.patch_px;
  if (rows_ < 1 || cols_ < 1 || rows_ * params_.patch_px != bev_.height() || cols_ * params_.patch_px != bev_.width()) {
    std::ostringstream os;
    os << "CostmapTiler: a " << bev_.width() << " x " << bev_.height() << " px BEV does not split into whole "
       << params_.patch_px << " px patches (choose x_max - x_min and 2 half_width as multiples of "
       << params_.patch_px / bev_.resolution << " m)";
    throw std::invalid_argument(os.str());
  }
}

TileBatch CostmapTiler::tile(const cv::Mat& bev, const cv::Mat& valid, bool bgr) const {
  if (bev.type() != CV_8UC3 || bev.cols != bev_.width() || bev.rows != bev_.height())
    throw std::invalid_argument("CostmapTiler::tile: the BEV must be CV_8UC3 of the BEV spec's size");
  if (valid.type() != CV_8UC1 || valid.size() != bev.size())
    throw std::invalid_argument("CostmapTiler::tile: the validity mask must be CV_8UC1 of the BEV's size");
  const int px = params_.patch_px;
  const std::size_t plane = static_cast<std::size_t>(px) * px;
  const int need = static_cast<int>(std::ceil(params_.min_valid_fraction * plane));
  TileBatch out;
  out.chw.reserve(static_cast<std::size_t>(rows_) * cols_ * 3 * plane);
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) {
      const cv::Rect roi(c * px, r * px, px, px);
      if (cv::countNonZero(valid(roi)) < need) continue;
      const std::size_t base = out.chw.size();
      out.chw.resize(base + 3 * plane);
      // Split the cell straight into the batch's three planes (RGB order for the model).
      std::vector<cv::Mat> planes{cv::Mat(px, px, CV_8UC1, &out.chw[base]),
                                  cv::Mat(px, px, CV_8UC1, &out.chw[base + plane]),
                                  cv::Mat(px, px, CV_8UC1, &out.chw[base + 2 * plane])};
      if (bgr) std::swap(planes[0], planes[2]);
      cv::split(bev(roi), planes);
      out.cells.push_back(r * cols_ + c);
    }
  return out;
}

TerrainCostmap CostmapTiler::assemble(const TileBatch& batch, const std::vector<float>& costs) const {
  if (costs.size() != batch.cells.size())
    throw std::invalid_argument("CostmapTiler::assemble: " + std::to_string(costs.size()) + " costs for " +
                                std::to_string(batch.cells.size()) + " cells");
  for (int c : batch.cells)  // a batch cut by another tiler (or edited) must not write outside the grid
    if (c < 0 || c >= rows_ * cols_)
      throw std::invalid_argument("CostmapTiler::assemble: cell index " + std::to_string(c) + " is not one of the " +
                                  std::to_string(rows_) + " x " + std::to_string(cols_) + " cells");
  TerrainCostmap m;
  m.bev = bev_;
  m.rows = rows_;
  m.cols = cols_;
  m.cell_m = cellMetres();
  m.cost.assign(static_cast<std::size_t>(rows_) * cols_, TerrainCostmap::kUnseen);
  for (std::size_t i = 0; i < costs.size(); ++i) m.cost[static_cast<std::size_t>(batch.cells[i])] = costs[i];
  return m;
}

BaseFrameCells<float> toBaseFrame(const TerrainCostmap& m) {
  BaseFrameCells<float> g;
  g.resolution = m.cell_m;
  g.width = m.rows;   // grid x = BEV x, increasing with decreasing BEV row
  g.height = m.cols;  // grid y = BEV y, increasing with decreasing BEV column
  g.origin_x = m.bev.x_max - m.rows * m.cell_m;
  g.origin_y = m.bev.half_width - m.cols * m.cell_m;
  g.data.assign(static_cast<std::size_t>(m.rows) * m.cols, TerrainCostmap::kUnseen);
  for (int iy = 0; iy < m.cols; ++iy)
    for (int ix = 0; ix < m.rows; ++ix)
      g.data[static_cast<std::size_t>(iy) * m.rows + ix] =
          m.cost[static_cast<std::size_t>(m.rows - 1 - ix) * m.cols + (m.cols - 1 - iy)];
  return g;
}

OccupancyCells toOccupancy(const TerrainCostmap& m) {
  const BaseFrameCells<float> g = toBaseFrame(m);
  OccupancyCells o;
  o.origin_x = g.origin_x;
  o.origin_y = g.origin_y;
  o.resolution = g.resolution;
  o.width = g.width;
  o.height = g.height;
  o.data.resize(g.data.size());
  for (std::size_t i = 0; i < g.data.size(); ++i) {
    const float c = g.data[i];
    o.data[i] = (c >= 0.0f && c <= 1.0f) ? static_cast<int8_t>(std::lround(100.0f * c)) : int8_t(-1);
  }
  return o;
}

int markInvalidCostsUnseen(std::vector<float>& costs) {
  int bad = 0;
  for (float& c : costs)
    if (!(c >= 0.0f && c <= 1.0f)) {  // also catches NaN
      c = TerrainCostmap::kUnseen;
      ++bad;
    }
  return bad;
}

}  // namespace core
}  // namespace sterling
