#include "sterling/core/se2.hpp"

#include <cmath>

#include "format.hpp"

namespace sterling {
namespace core {

double wrapAngle(double angle) {
  double a = std::remainder(angle, 2.0 * M_PI);  // in [-pi, pi]
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

Eigen::Matrix3d Pose2D::matrix() const {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix3d m;
  m << c, -s, x, s, c, y, 0.0, 0.0, 1.0;
  return m;
}

Pose2D Pose2D::inverse() const {
  const double c = std::cos(theta), s = std::sin(theta);
  return {-c * x - s * y, s * x - c * y, wrapAngle(-theta)};
}

Pose2D Pose2D::compose(const Pose2D& o) const {
  const double c = std::cos(theta), s = std::sin(theta);
  return {x + c * o.x - s * o.y, y + s * o.x + c * o.y, wrapAngle(theta + o.theta)};
}

double Pose2D::distanceTo(const Pose2D& o) const { return std::hypot(x - o.x, y - o.y); }

bool Pose2D::isFinite() const {
  return std::isfinite(x) && std::isfinite(y) && std::isfinite(theta);
}

bool yawFromQuaternion(double w, double x, double y, double z, double& yaw, std::string& why) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (!std::isfinite(n) || std::abs(n - 1.0) > 0.05) {
    why = detail::format("orientation quaternion has norm %.3g (must be 1 +- 0.05)", n);
    return false;
  }
  w /= n, x /= n, y /= n, z /= n;
  yaw = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  return true;
}

}  // namespace core
}  // namespace sterling
