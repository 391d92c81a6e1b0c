// SE(2) poses of the robot in the odometry plane. ROS-free.
#pragma once

#include <Eigen/Core>
#include <string>

namespace sterling {
namespace core {

/// A planar pose: position in metres, heading in radians (counter-clockwise from +x).
/// As a transform it maps points of the child frame (the robot's base_link footprint)
/// into the parent frame (odom or world).
struct Pose2D {
  double x = 0.0;      ///< m
  double y = 0.0;      ///< m
  double theta = 0.0;  ///< rad

  /// Homogeneous 3x3 matrix mapping child (x, y, 1) to parent (x, y, 1).
  Eigen::Matrix3d matrix() const;
  Pose2D inverse() const;
  /// this * other: apply `other` in the frame of `this`.
  Pose2D compose(const Pose2D& other) const;
  double distanceTo(const Pose2D& other) const;
  bool isFinite() const;
};

/// Wraps an angle to (-pi, pi].
double wrapAngle(double angle);

/// Heading (rad) of an orientation quaternion (w, x, y, z) about the vertical: false, and `why`
/// naming the norm, unless the quaternion's norm is 1 +- 0.05 (a driver's uninitialised or
/// unnormalised orientation: its yaw would be wrong). The planner's odometry and `extract` both read
/// odometry's heading through this.
bool yawFromQuaternion(double w, double x, double y, double z, double& yaw, std::string& why);

}  // namespace core
}  // namespace sterling
