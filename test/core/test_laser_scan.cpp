// core::scanToPoints: a LaserScan's ranges -> obstacle points, REP 117's special values.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "sterling/core/laser_scan.hpp"

using namespace sterling::core;

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
const ScanGeometry kGeometry{static_cast<float>(-M_PI / 2), static_cast<float>(M_PI / 4), 0.1f, 10.0f};

ScanPoints convert(const std::vector<float>& ranges, const Eigen::Isometry3d& T = Eigen::Isometry3d::Identity()) {
  return scanToPoints(kGeometry, ranges.data(), ranges.size(), T);
}
}  // namespace

TEST(LaserScan, ReturnsWithinTheLimitsArePointsOnTheirBeams) {
  const ScanPoints s = convert({1.0f, 0.1f, 10.0f});  // -90, -45, 0 deg; the limits themselves count
  ASSERT_EQ(s.points.size(), 3u);
  EXPECT_NEAR(s.points[0].x(), 0.0, 1e-6);
  EXPECT_NEAR(s.points[0].y(), -1.0, 1e-6);
  EXPECT_NEAR(s.points[1].x(), 0.1 * std::sqrt(0.5), 1e-7);
  EXPECT_NEAR(s.points[1].y(), -0.1 * std::sqrt(0.5), 1e-7);
  EXPECT_NEAR(s.points[2].x(), 10.0, 1e-5);
  EXPECT_EQ(s.too_close + s.free_rays + s.invalid, 0u);
  EXPECT_TRUE(s.informative());
}

TEST(LaserScan, PlusInfinityIsAFreeRayAndSaysTheWorldIsClear) {
  const ScanPoints s = convert({kInf, kInf, kInf});
  EXPECT_TRUE(s.points.empty());
  EXPECT_EQ(s.free_rays, 3u);
  EXPECT_TRUE(s.informative());  // all clear is information: it replaces the obstacles seen before
}

TEST(LaserScan, MinusInfinityIsAnObstacleTooCloseToMeasure) {
  // Dropping it read a scanner blinded by something against it as an empty world.
  const ScanPoints s = convert({-kInf, 2.0f, -kInf});
  ASSERT_EQ(s.points.size(), 3u);
  EXPECT_EQ(s.too_close, 2u);
  EXPECT_NEAR(s.points[0].norm(), kGeometry.range_min, 1e-7);
  EXPECT_NEAR(s.points[2].norm(), kGeometry.range_min, 1e-7);
  EXPECT_NEAR(s.points[0].y(), -kGeometry.range_min, 1e-7);  // each on its own beam: k = 0 at -90 deg,
  EXPECT_NEAR(s.points[2].x(), kGeometry.range_min, 1e-7);   // k = 2 at 0 deg
}

TEST(LaserScan, NaNAndRangesOutsideTheLimitsMeasuredNothing) {
  const ScanPoints s = convert({kNaN, 0.05f, 10.5f, -1.0f, 0.0f});
  EXPECT_TRUE(s.points.empty());
  EXPECT_EQ(s.invalid, 5u);
  EXPECT_FALSE(s.informative());  // must not replace what earlier scans saw
  const ScanPoints mixed = convert({kNaN, 3.0f});
  EXPECT_EQ(mixed.points.size(), 1u);
  EXPECT_EQ(mixed.invalid, 1u);
  EXPECT_TRUE(mixed.informative());
}

TEST(LaserScan, BeamAnglesAreComputedInFloatAsTheMessageDefinesThem) {
  // 1081 beams of a 270 deg scanner: beam k at angle_min + k * angle_increment in float.
  ScanGeometry g{static_cast<float>(-0.75 * M_PI), static_cast<float>(1.5 * M_PI / 1080), 0.05f, 30.0f};
  std::vector<float> ranges(1081, 5.0f);
  const ScanPoints s = scanToPoints(g, ranges.data(), ranges.size());
  ASSERT_EQ(s.points.size(), ranges.size());
  for (std::size_t k : {0u, 540u, 1080u}) {
    const double a = g.angle_min + k * g.angle_increment;
    EXPECT_DOUBLE_EQ(s.points[k].x(), 5.0 * std::cos(a));
    EXPECT_DOUBLE_EQ(s.points[k].y(), 5.0 * std::sin(a));
  }
}

TEST(LaserScan, PointsAreInTheFrameTheTransformMapsIntoAndNonFiniteOnesAreDropped) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(0.3, 0.0, 0.5));
  T.rotate(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));  // upside down: its y is -y
  const ScanPoints s = convert({2.0f, 2.0f, 2.0f}, T);
  ASSERT_EQ(s.points.size(), 3u);
  EXPECT_NEAR(s.points[0].x(), 0.3, 1e-6);
  EXPECT_NEAR(s.points[0].y(), 2.0, 1e-6);
  EXPECT_NEAR(s.points[2].x(), 2.3, 1e-6);
  Eigen::Isometry3d broken = Eigen::Isometry3d::Identity();
  broken.translation().x() = std::numeric_limits<double>::quiet_NaN();
  const ScanPoints none = convert({2.0f, 2.0f}, broken);
  EXPECT_TRUE(none.points.empty());
  EXPECT_EQ(none.invalid, 2u);
  EXPECT_FALSE(none.informative());
}
