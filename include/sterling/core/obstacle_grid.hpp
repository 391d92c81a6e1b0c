// Obstacle points (a laser scan, a projected point cloud) bucketed in square cells, so that the arc
// planner's collision and clearance checks at one state visit the points that can be inside, or
// within a margin of, the footprint there, instead of every point of the scan. ROS-free.
//
// Why: the planner checks every arc at collision_step (2 cm) intervals; with every point tested at
// every state, a 20000-point cloud of a corridor's walls took 157-178 ms per plan against the 50 ms
// control period (README, sterling/PlannerNodelet, "Dense scans"). The visit is a superset of the points within
// the margin, so the tests the planner applies to them, and so its arcs, are those of the full scan.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sterling/core/se2.hpp"

namespace sterling {
namespace core {

class ObstacleGrid {
 public:
  /// The finite points of `points` within `radius` m of the origin, in cells `cell` m wide.
  /// @throws std::invalid_argument unless radius and cell are finite and > 0, the grid has at most
  ///         4e6 cells and `points` at most 2^32 - 1 points.
  ObstacleGrid(const std::vector<Eigen::Vector2d>& points, double radius, double cell);

  bool empty() const { return points_.empty(); }
  std::size_t size() const { return points_.size(); }
  double radius() const { return radius_; }
  double cell() const { return cell_; }

  /// Calls `f(point)` for every kept point in a cell that can hold points within `margin` m of the
  /// box of half sizes (half_l, half_w) centred at `pose` along its heading: all points within the
  /// margin, and some farther. `margin` is read again before each cell, so a caller shrinking it (a
  /// running minimum distance) prunes the rest. Stops at the first `f` that returns true.
  /// @return whether some `f` returned true.
  template <class F>
  bool visitNear(const Pose2D& pose, double half_l, double half_w, const double& margin, F&& f) const;

  /// Distance from a point (x, y) in a box's frame to the centred box of half sizes (half_l,
  /// half_w); 0 inside.
  static double boxDistance(double x, double y, double half_l, double half_w) {
    const double dx = std::max(std::abs(x) - half_l, 0.0), dy = std::max(std::abs(y) - half_w, 0.0);
    return std::hypot(dx, dy);
  }

 private:
  // The cell of coordinate v along either axis, clamped to the grid (as a double first: a pose or
  // margin far outside the grid, or infinite, is no overflowing cast).
  int cellIndex(double v) const {
    const double i = std::floor((v + radius_) / cell_);
    return i <= 0.0 ? 0 : i >= n_ - 1 ? n_ - 1 : static_cast<int>(i);
  }

  double radius_, cell_;
  int n_ = 0;                          // cells per side, covering [-radius, radius]^2
  std::vector<std::uint32_t> start_;   // points of cell i: points_[start_[i] .. start_[i + 1])
  std::vector<Eigen::Vector2d> points_;
};

template <class F>
bool ObstacleGrid::visitNear(const Pose2D& pose, double half_l, double half_w, const double& margin, F&& f) const {
  if (points_.empty()) return false;
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  // Axis-aligned bounds of the box grown by the margin, in cells (clamped to the grid). 1e-9 m more
  // here and below: rounding never drops a point the caller's own test would take.
  constexpr double slack = 1e-9;
  const double reach_x = std::abs(c) * half_l + std::abs(s) * half_w + margin + slack;
  const double reach_y = std::abs(s) * half_l + std::abs(c) * half_w + margin + slack;
  const int x0 = cellIndex(pose.x - reach_x), x1 = cellIndex(pose.x + reach_x);
  const int y0 = cellIndex(pose.y - reach_y), y1 = cellIndex(pose.y + reach_y);
  // A cell's points are within its half diagonal of its centre, and the distance to a box changes
  // by at most as much: a cell whose centre is farther than margin + that holds no point within the
  // margin.
  const double half_diag = 0.5 * std::sqrt(2.0) * cell_ + slack;
  for (int ix = x0; ix <= x1; ++ix) {
    for (int iy = y0; iy <= y1; ++iy) {
      const std::size_t k = static_cast<std::size_t>(ix) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(iy);
      const std::uint32_t b = start_[k], e = start_[k + 1];
      if (b == e) continue;
      const double dx = -radius_ + (ix + 0.5) * cell_ - pose.x, dy = -radius_ + (iy + 0.5) * cell_ - pose.y;
      if (boxDistance(c * dx + s * dy, -s * dx + c * dy, half_l, half_w) > margin + half_diag) continue;
      for (std::uint32_t i = b; i < e; ++i)
        if (f(points_[i])) return true;
    }
  }
  return false;
}

}  // namespace core
}  // namespace sterling
