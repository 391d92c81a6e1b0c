// A planar laser scan's ranges -> obstacle points in the base frame, with REP 117's special values:
// +inf is "no return within range_max" (the ray is free), -inf is "an object closer than
// range_min" (an obstacle, placed at range_min on its ray), NaN and finite values outside
// [range_min, range_max] are no measurement at all. The planner nodelet and the benchmark both
// convert scans here, so what the benchmark measures is what the robot does with its scanner.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

namespace sterling {
namespace core {

/// sensor_msgs/LaserScan's geometry, in its own float32: the beam angles are computed in float,
/// angle_min + k * angle_increment, as the message defines them.
struct ScanGeometry {
  float angle_min = 0.0f;        ///< rad
  float angle_increment = 0.0f;  ///< rad
  float range_min = 0.0f;        ///< m
  float range_max = 0.0f;        ///< m
};

struct ScanPoints {
  std::vector<Eigen::Vector2d> points;  ///< obstacles in the base frame (too-close returns included)
  std::size_t too_close = 0;            ///< -inf ranges, placed at range_min
  std::size_t free_rays = 0;            ///< +inf ranges: nothing within range_max
  std::size_t invalid = 0;              ///< NaN, or finite outside [range_min, range_max]
  /// False when the scan says nothing about the world (every range NaN or out of limits): it must
  /// not replace what earlier scans saw. A scan of free rays only does say something: all clear.
  bool informative() const { return !points.empty() || free_rays > 0; }
};

ScanPoints scanToPoints(const ScanGeometry& geometry, const float* ranges, std::size_t n,
                        const Eigen::Isometry3d& base_from_scanner = Eigen::Isometry3d::Identity());

}  // namespace core
}  // namespace sterling
