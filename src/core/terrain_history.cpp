#include "sterling/core/terrain_history.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace sterling {
namespace core {

float CostGrid::at(double x, double y) const {
  // odom -> grid frame
  const double dx = x - origin.x, dy = y - origin.y;
  const double c = std::cos(origin.theta), s = std::sin(origin.theta);
  const double gx = c * dx + s * dy, gy = -s * dx + c * dy;
  const double fx = std::floor(gx / resolution), fy = std::floor(gy / resolution);
  if (!(fx >= 0.0 && fy >= 0.0 && fx < width && fy < height)) return -1.0f;
  return cost[static_cast<std::size_t>(fy) * width + static_cast<std::size_t>(fx)];
}

CostGrid CostGrid::fromCostmap(const TerrainCostmap& map, const Pose2D& base_in_odom, double stamp) {
  BaseFrameCells<float> cells = toBaseFrame(map);
  CostGrid g;
  g.resolution = cells.resolution;
  g.width = cells.width;
  g.height = cells.height;
  g.stamp = stamp;
  g.origin = base_in_odom.compose(Pose2D{cells.origin_x, cells.origin_y, 0.0});
  g.cost = std::move(cells.data);
  return g;
}

void CostGrid::validate() const {
  if (!(resolution > 0.0) || !std::isfinite(resolution))
    throw std::invalid_argument("CostGrid: resolution must be > 0 m, got " + std::to_string(resolution));
  if (width <= 0 || height <= 0 || cost.size() != static_cast<std::size_t>(width) * height)
    throw std::invalid_argument("CostGrid: " + std::to_string(cost.size()) + " costs for a " + std::to_string(width) +
                                " x " + std::to_string(height) + " grid");
  if (!origin.isFinite() || !std::isfinite(stamp)) throw std::invalid_argument("CostGrid: non-finite origin or stamp");
}

void TerrainHistoryParams::validate() const {
  if (!(max_age >= 0.0) || !std::isfinite(max_age))
    throw std::invalid_argument("TerrainHistoryParams.max_age must be >= 0 s, got " + std::to_string(max_age));
  if (max_grids < 1) throw std::invalid_argument("TerrainHistoryParams.max_grids must be >= 1");
}

TerrainHistory::TerrainHistory(const TerrainHistoryParams& params) : params_(params) { params_.validate(); }

void TerrainHistory::add(CostGrid grid) {
  grid.validate();
  if (!grids_.empty() && grid.stamp < grids_.back().stamp - 1.0) grids_.clear();
  grids_.push_back(std::move(grid));
  const double newest = grids_.back().stamp;
  while (grids_.size() > static_cast<std::size_t>(params_.max_grids) ||
         (grids_.size() > 1 && grids_.front().stamp < newest - params_.max_age))
    grids_.pop_front();
}

double TerrainHistory::at(double x, double y) const {
  for (auto it = grids_.rbegin(); it != grids_.rend(); ++it) {
    const float c = it->at(x, y);
    if (c >= 0.0f) return c;
  }
  return -1.0;
}

}  // namespace core
}  // namespace sterling
