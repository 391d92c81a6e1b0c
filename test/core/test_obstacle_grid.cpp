#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "sterling/core/obstacle_grid.hpp"

using namespace sterling::core;

namespace {

// Distance from world point o to the box at pose q.
double boxDistance(const Pose2D& q, const Eigen::Vector2d& o, double hl, double hw) {
  const double c = std::cos(q.theta), s = std::sin(q.theta), dx = o.x() - q.x, dy = o.y() - q.y;
  return ObstacleGrid::boxDistance(c * dx + s * dy, -s * dx + c * dy, hl, hw);
}

std::vector<Eigen::Vector2d> randomPoints(std::mt19937& rng, int n, double extent) {
  std::uniform_real_distribution<double> u(-extent, extent);
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng));
  return pts;
}

}  // namespace

TEST(ObstacleGrid, KeepsTheFinitePointsWithinItsRadius) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const ObstacleGrid g({{1.0, 0.0}, {nan, 0.0}, {0.0, inf}, {3.0, 4.0}, {5.0, 0.1}, {-2.0, -2.0}}, 5.0, 0.1);
  EXPECT_EQ(g.size(), 3u);  // (1, 0), (3, 4) on the circle, (-2, -2); not NaN, inf, or (5, 0.1) outside
  EXPECT_FALSE(g.empty());
  EXPECT_TRUE(ObstacleGrid({}, 5.0, 0.1).empty());
  const double margin = 100.0;
  std::vector<Eigen::Vector2d> seen;
  g.visitNear({0.0, 0.0, 0.0}, 1.0, 1.0, margin, [&](const Eigen::Vector2d& p) {
    seen.push_back(p);
    return false;
  });
  EXPECT_EQ(seen.size(), 3u);
}

// The property the planner relies on: every point within the margin of the box is visited, at any
// pose, box and cell size (points farther may be visited too).
TEST(ObstacleGrid, VisitsEveryPointWithinTheMarginOfTheBox) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
  for (double cell : {0.03, 0.1, 0.37, 2.0}) {
    const std::vector<Eigen::Vector2d> pts = randomPoints(rng, 3000, 6.0);
    const ObstacleGrid g(pts, 9.0, cell);  // covers the square's corners
    ASSERT_EQ(g.size(), pts.size());
    for (int trial = 0; trial < 200; ++trial) {
      const Pose2D q{4.0 * u(rng), 4.0 * u(rng), M_PI * u(rng)};
      const double hl = 0.05 + pos(rng), hw = 0.05 + 0.5 * pos(rng), margin = trial % 4 == 0 ? 0.0 : 1.5 * pos(rng);
      std::size_t visited_within = 0, within = 0;
      g.visitNear(q, hl, hw, margin, [&](const Eigen::Vector2d& o) {
        if (boxDistance(q, o, hl, hw) <= margin) ++visited_within;
        return false;
      });
      for (const auto& o : pts) within += boxDistance(q, o, hl, hw) <= margin;
      ASSERT_EQ(visited_within, within) << "cell " << cell << " trial " << trial << " margin " << margin;
    }
  }
}

TEST(ObstacleGrid, PrunesCellsFarFromTheBox) {
  std::mt19937 rng(3);
  const std::vector<Eigen::Vector2d> pts = randomPoints(rng, 20000, 5.0);
  const double radius = 7.5, cell = 0.1;
  const ObstacleGrid g(pts, radius, cell);
  const Pose2D q{1.0, 1.0, 0.7};
  const double hl = 0.3, hw = 0.2;
  std::size_t visited = 0, inside = 0, in_bounds = 0;
  g.visitNear(q, hl, hw, 0.0, [&](const Eigen::Vector2d& o) {
    ++visited;
    inside += boxDistance(q, o, hl, hw) == 0.0;
    return false;
  });
  // Without the per-cell test the visit would be every point in the cells of the box's axis-aligned
  // bounds (about 0.5 m^2 of cells here, against the box's 0.24 m^2).
  const double ex = std::abs(std::cos(q.theta)) * hl + std::abs(std::sin(q.theta)) * hw;
  const double ey = std::abs(std::sin(q.theta)) * hl + std::abs(std::cos(q.theta)) * hw;
  auto cellOf = [&](double v) { return static_cast<int>(std::floor((v + radius) / cell)); };
  for (const auto& o : pts)
    in_bounds += cellOf(o.x()) >= cellOf(q.x - ex) && cellOf(o.x()) <= cellOf(q.x + ex) &&
                 cellOf(o.y()) >= cellOf(q.y - ey) && cellOf(o.y()) <= cellOf(q.y + ey);
  EXPECT_GT(inside, 30u);  // 200 points per m^2: about 48 in the box
  EXPECT_GE(visited, inside);
  EXPECT_LT(visited, in_bounds * 3 / 4) << visited << " of " << in_bounds << " points in the bounds' cells";
}

// Far poses and an infinite margin are clamped to the grid, not cast out of range.
TEST(ObstacleGrid, FarPosesAndAnInfiniteMarginStayInTheGrid) {
  std::mt19937 rng(5);
  const ObstacleGrid g(randomPoints(rng, 500, 3.0), 5.0, 0.1);
  std::size_t n = 0;
  const double inf = std::numeric_limits<double>::infinity();
  g.visitNear({0.0, 0.0, 0.3}, 0.2, 0.2, inf, [&](const Eigen::Vector2d&) { return ++n, false; });
  EXPECT_EQ(n, g.size());
  n = 0;
  g.visitNear({1e300, -1e300, 0.0}, 0.2, 0.2, 0.0, [&](const Eigen::Vector2d&) { return ++n, false; });
  EXPECT_EQ(n, 0u);
}

TEST(ObstacleGrid, StopsAtTheFirstPointTheCallerTakes) {
  std::vector<Eigen::Vector2d> pts(50, Eigen::Vector2d(0.5, 0.0));
  const ObstacleGrid g(pts, 2.0, 0.1);
  int calls = 0;
  EXPECT_TRUE(g.visitNear({0.0, 0.0, 0.0}, 1.0, 1.0, 0.0, [&](const Eigen::Vector2d&) { return ++calls == 3; }));
  EXPECT_EQ(calls, 3);
  EXPECT_FALSE(g.visitNear({0.0, 0.0, 0.0}, 1.0, 1.0, 0.0, [&](const Eigen::Vector2d&) { return false; }));
}

// The margin is read before each cell: a caller lowering it (a running minimum) visits fewer points.
TEST(ObstacleGrid, AShrinkingMarginPrunesTheRest) {
  std::mt19937 rng(11);
  const ObstacleGrid g(randomPoints(rng, 5000, 5.0), 7.5, 0.1);
  auto count = [&](bool shrink) {
    double margin = 2.0;
    std::size_t n = 0;
    g.visitNear({0.0, 0.0, 0.0}, 0.3, 0.2, margin, [&](const Eigen::Vector2d& o) {
      ++n;
      if (shrink) margin = std::min(margin, boxDistance({0.0, 0.0, 0.0}, o, 0.3, 0.2));
      return false;
    });
    return n;
  };
  EXPECT_LT(count(true), count(false) / 2);
}

TEST(ObstacleGrid, RefusesBadGeometry) {
  EXPECT_THROW(ObstacleGrid({}, 0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(ObstacleGrid({}, 5.0, -0.1), std::invalid_argument);
  EXPECT_THROW(ObstacleGrid({}, std::numeric_limits<double>::infinity(), 0.1), std::invalid_argument);
  EXPECT_THROW(ObstacleGrid({}, 5.0, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(ObstacleGrid({}, 1000.0, 0.1), std::invalid_argument);  // 2e8 cells
  EXPECT_NO_THROW(ObstacleGrid({}, 1000.0, 1.0));
}
