#include "sterling/core/obstacle_grid.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace sterling {
namespace core {

ObstacleGrid::ObstacleGrid(const std::vector<Eigen::Vector2d>& points, double radius, double cell)
    : radius_(radius), cell_(cell) {
  if (!(std::isfinite(radius) && radius > 0.0) || !(std::isfinite(cell) && cell > 0.0))
    throw std::invalid_argument("ObstacleGrid: radius and cell must be finite and > 0 m, got " + std::to_string(radius) +
                                " and " + std::to_string(cell));
  const double side = std::ceil(2.0 * radius / cell);
  if (!(side * side <= 4e6))
    throw std::invalid_argument("ObstacleGrid: " + std::to_string(side) + " x " + std::to_string(side) +
                                " cells of " + std::to_string(cell) + " m over a radius of " + std::to_string(radius) +
                                " m: more than 4e6 cells");
  const double r2 = radius * radius;
  auto kept_point = [&](const Eigen::Vector2d& p) {
    return std::isfinite(p.x()) && std::isfinite(p.y()) && p.squaredNorm() <= r2;
  };
  if (points.size() >= std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("ObstacleGrid: " + std::to_string(points.size()) + " points, more than 2^32 - 1");
  n_ = std::max(1, static_cast<int>(side));
  // Counting sort into one array (two passes, no per-cell vectors: the planner builds one per plan).
  const std::size_t cells = static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_);
  std::vector<std::uint32_t> cell_of;
  cell_of.reserve(points.size());
  start_.assign(cells + 1, 0);
  std::vector<std::size_t> kept;
  kept.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d& p = points[i];
    if (!kept_point(p)) continue;
    const std::size_t k = static_cast<std::size_t>(cellIndex(p.x())) * static_cast<std::size_t>(n_) +
                          static_cast<std::size_t>(cellIndex(p.y()));
    cell_of.push_back(static_cast<std::uint32_t>(k));
    kept.push_back(i);
    ++start_[k + 1];
  }
  for (std::size_t k = 0; k < cells; ++k) start_[k + 1] += start_[k];
  points_.resize(kept.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t j = 0; j < kept.size(); ++j) points_[fill[cell_of[j]]++] = points[kept[j]];
}

}  // namespace core
}  // namespace sterling
