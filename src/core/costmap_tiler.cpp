#include "sterling/core/costmap_tiler.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "format.hpp"

namespace sterling {
namespace core {

bool TerrainCostmap::contains(double x, double y) const {
  const double r = (bev.x_max - offset_m - x) / cell_m, c = (bev.half_width - offset_m - y) / cell_m;
  return r >= 0.0 && c >= 0.0 && r < rows && c < cols;
}

float TerrainCostmap::at(double x, double y) const {
  if (!contains(x, y)) return kUnseen;
  const int r = static_cast<int>((bev.x_max - offset_m - x) / cell_m);
  const int c = static_cast<int>((bev.half_width - offset_m - y) / cell_m);
  return cost[static_cast<std::size_t>(r) * cols + c];
}

void TerrainCostmap::cellCentre(int row, int col, double& x, double& y) const {
  x = bev.x_max - offset_m - (row + 0.5) * cell_m;
  y = bev.half_width - offset_m - (col + 0.5) * cell_m;
}

namespace {
// 0 (tiling) or a divisor of the patch: the squares then start on the patch grid.
bool strideFitsPatch(int stride_px, int patch_px) {
  return stride_px >= 0 && stride_px <= patch_px && (stride_px == 0 || patch_px % stride_px == 0);
}
}  // namespace

void TilerParams::validate() const {
  if (patch_px < 2 || patch_px > 1024) throw std::invalid_argument("TilerParams.patch_px must be in [2, 1024]");
  if (!strideFitsPatch(stride_px, patch_px))
    throw std::invalid_argument("TilerParams.stride_px must be 0 (tiling) or a divisor of patch_px (" +
                                std::to_string(patch_px) + "), got " + std::to_string(stride_px));
  if (!(min_valid_fraction >= 0.0 && min_valid_fraction <= 1.0))
    throw std::invalid_argument("TilerParams.min_valid_fraction must be in [0, 1]");
}

bool bevMatchesModelResolution(double bev_px_per_m, double model_px_per_m, std::string& why) {
  if (std::isfinite(bev_px_per_m) && std::isfinite(model_px_per_m) &&
      std::abs(bev_px_per_m - model_px_per_m) <= 1e-6 * std::abs(model_px_per_m))
    return true;
  why = detail::format("the BEV has %.3f px/m but the model expects %.3f px/m", bev_px_per_m, model_px_per_m);
  return false;
}

TilerParams tilerParamsFor(const TilerParams& requested, int model_dense_stride_px, std::string& why) {
  TilerParams p = requested;
  why.clear();
  // The stride is the operator's (~costmap/stride_px), the patch the model's: a stride that does not
  // divide this model's patch is refused like a dense mode the model lacks, not thrown on each frame.
  if (!strideFitsPatch(p.stride_px, p.patch_px)) {
    why = "stride_px " + std::to_string(p.stride_px) + " does not divide the model's patch of " +
          std::to_string(p.patch_px) + " px";
    p.stride_px = 0;
    return p;
  }
  if (!p.dense()) return p;
  if (model_dense_stride_px <= 0)
    why = "the model has no dense mode (exported before it existed: export it again)";
  else if (p.stride() % model_dense_stride_px != 0)
    why = "stride_px " + std::to_string(p.stride()) + " is not a multiple of the model's dense stride " +
          std::to_string(model_dense_stride_px) + " px";
  if (!why.empty()) p.stride_px = 0;
  return p;
}

CostmapTiler::CostmapTiler(const BevSpec& bev, const TilerParams& params) : bev_(bev), params_(params) {
  bev_.validate();
  params_.validate();
  const int px = params_.patch_px, s = params_.stride();
  if (bev_.height() < px || bev_.width() < px || bev_.height() % px != 0 || bev_.width() % px != 0) {
    std::ostringstream os;
    os << "CostmapTiler: a " << bev_.width() << " x " << bev_.height() << " px BEV does not split into whole "
       << px << " px patches (choose x_max - x_min and 2 half_width as multiples of " << px / bev_.resolution << " m)";
    throw std::invalid_argument(os.str());
  }
  // Squares at every s px from the far-left corner; tiled (s = px) these are the H / px patches.
  rows_ = (bev_.height() - px) / s + 1;
  cols_ = (bev_.width() - px) / s + 1;
}

int CostmapTiler::seenPixelsNeeded() const {
  return static_cast<int>(std::ceil(params_.min_valid_fraction * params_.patch_px * params_.patch_px));
}

TerrainCostmap CostmapTiler::emptyMap() const {
  TerrainCostmap m;
  m.bev = bev_;
  m.rows = rows_;
  m.cols = cols_;
  m.cell_m = cellMetres();
  m.window_m = params_.patch_px / bev_.resolution;
  m.offset_m = offsetMetres();
  m.cost.assign(static_cast<std::size_t>(rows_) * cols_, TerrainCostmap::kUnseen);
  return m;
}

TileBatch CostmapTiler::tile(const cv::Mat& bev, const cv::Mat& valid, bool bgr) const {
  if (bev.type() != CV_8UC3 || bev.cols != bev_.width() || bev.rows != bev_.height())
    throw std::invalid_argument("CostmapTiler::tile: the BEV must be CV_8UC3 of the BEV spec's size");
  if (valid.type() != CV_8UC1 || valid.size() != bev.size())
    throw std::invalid_argument("CostmapTiler::tile: the validity mask must be CV_8UC1 of the BEV's size");
  const int px = params_.patch_px, stride = params_.stride();
  const std::size_t plane = static_cast<std::size_t>(px) * px;
  const int need = seenPixelsNeeded();
  TileBatch out;
  out.chw.reserve(static_cast<std::size_t>(rows_) * cols_ * 3 * plane);
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) {
      const cv::Rect roi(c * stride, r * stride, px, px);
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
  TerrainCostmap m = emptyMap();
  for (std::size_t i = 0; i < costs.size(); ++i) m.cost[static_cast<std::size_t>(batch.cells[i])] = costs[i];
  return m;
}

std::vector<uint8_t> CostmapTiler::wholeImage(const cv::Mat& bev, bool bgr) const {
  if (bev.type() != CV_8UC3 || bev.cols != bev_.width() || bev.rows != bev_.height())
    throw std::invalid_argument("CostmapTiler::wholeImage: the BEV must be CV_8UC3 of the BEV spec's size");
  const std::size_t plane = static_cast<std::size_t>(bev.rows) * bev.cols;
  std::vector<uint8_t> chw(3 * plane);
  std::vector<cv::Mat> planes{cv::Mat(bev.rows, bev.cols, CV_8UC1, &chw[0]),
                              cv::Mat(bev.rows, bev.cols, CV_8UC1, &chw[plane]),
                              cv::Mat(bev.rows, bev.cols, CV_8UC1, &chw[2 * plane])};
  if (bgr) std::swap(planes[0], planes[2]);
  cv::split(bev, planes);
  return chw;
}

TerrainCostmap CostmapTiler::assembleDense(const std::vector<float>& dense, int dense_rows, int dense_cols,
                                           int model_stride_px, const cv::Mat& valid) const {
  const int px = params_.patch_px, s = params_.stride();
  if (model_stride_px < 1 || s % model_stride_px != 0)
    throw std::invalid_argument("CostmapTiler::assembleDense: stride_px " + std::to_string(s) +
                                " is not a multiple of the model's dense stride " + std::to_string(model_stride_px));
  const int want_rows = (bev_.height() - px) / model_stride_px + 1, want_cols = (bev_.width() - px) / model_stride_px + 1;
  if (dense_rows != want_rows || dense_cols != want_cols ||
      dense.size() != static_cast<std::size_t>(dense_rows) * static_cast<std::size_t>(dense_cols))
    throw std::invalid_argument("CostmapTiler::assembleDense: " + std::to_string(dense.size()) + " costs as " +
                                std::to_string(dense_rows) + " x " + std::to_string(dense_cols) + ", expected " +
                                std::to_string(want_rows) + " x " + std::to_string(want_cols) + " for this BEV");
  if (valid.type() != CV_8UC1 || valid.cols != bev_.width() || valid.rows != bev_.height())
    throw std::invalid_argument("CostmapTiler::assembleDense: the validity mask must be CV_8UC1 of the BEV's size");
  cv::Mat seen, sum;
  cv::compare(valid, 0, seen, cv::CMP_NE);  // 255 where seen
  cv::integral(seen, sum, CV_32S);          // (H + 1) x (W + 1) sums of 255s
  const int need = seenPixelsNeeded(), k = s / model_stride_px;
  TerrainCostmap m = emptyMap();
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c) {
      const int y0 = r * s, x0 = c * s;
      const int n = (sum.at<int>(y0 + px, x0 + px) - sum.at<int>(y0, x0 + px) - sum.at<int>(y0 + px, x0) +
                     sum.at<int>(y0, x0)) / 255;
      if (n < need) continue;
      m.cost[static_cast<std::size_t>(r) * cols_ + c] = dense[static_cast<std::size_t>(r * k) * dense_cols + c * k];
    }
  return m;
}

BaseFrameCells<float> toBaseFrame(const TerrainCostmap& m) {
  BaseFrameCells<float> g;
  g.resolution = m.cell_m;
  g.width = m.rows;   // grid x = BEV x, increasing with decreasing BEV row
  g.height = m.cols;  // grid y = BEV y, increasing with decreasing BEV column
  g.origin_x = m.bev.x_max - m.offset_m - m.rows * m.cell_m;
  g.origin_y = m.bev.half_width - m.offset_m - m.cols * m.cell_m;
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
