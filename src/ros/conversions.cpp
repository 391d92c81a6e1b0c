#include "sterling/ros/conversions.hpp"

#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace sterling {
namespace ros_glue {
namespace {

// printf-style, as the ROS log macros format, so a reason logged with "%s: %s" reads exactly as
// the nodelets' messages did when they formatted it themselves.
__attribute__((format(printf, 1, 2))) std::string format(const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, fmt, args);
  va_end(args);
  std::string out(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(&out[0], out.size() + 1, fmt, again);
  va_end(again);
  return out;
}

}  // namespace

core::Pose2D toPose2D(const geometry_msgs::Pose& pose) {
  return core::Pose2D{pose.position.x, pose.position.y, tf2::getYaw(pose.orientation)};
}

core::Pose2D toPose2D(const geometry_msgs::Transform& transform) {
  return core::Pose2D{transform.translation.x, transform.translation.y, tf2::getYaw(transform.rotation)};
}

void toOccupancyGrid(const core::TerrainCostmap& map, const std_msgs::Header& header, nav_msgs::OccupancyGrid& grid) {
  grid.header = header;
  grid.info.map_load_time = header.stamp;
  core::OccupancyCells cells = core::toOccupancy(map);
  grid.info.resolution = static_cast<float>(cells.resolution);
  grid.info.width = static_cast<uint32_t>(cells.width);    // along +x
  grid.info.height = static_cast<uint32_t>(cells.height);  // along +y
  geometry_msgs::Pose origin;  // the corner at (x_min, -half_width) in the BEV's frame
  origin.position.x = cells.origin_x;
  origin.position.y = cells.origin_y;
  origin.orientation.w = 1.0;
  grid.info.origin = origin;
  grid.data = std::move(cells.data);
}

bool viewOccupancyGrid(const nav_msgs::OccupancyGrid& grid, OccupancyGridView& view, std::string& why) {
  const auto& i = grid.info;
  const auto& q = i.origin.orientation;
  const double qn = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  if (!std::isfinite(qn) || std::abs(qn - 1.0) > 0.05) {
    why = format("costmap origin orientation has quaternion norm %.3g; ignored", qn);
    return false;
  }
  view.origin = toPose2D(i.origin);
  view.resolution = i.resolution;
  view.width = static_cast<int>(std::min<uint32_t>(i.width, 1u << 30));
  view.height = static_cast<int>(std::min<uint32_t>(i.height, 1u << 30));
  view.data = grid.data.data();
  view.size = grid.data.size();
  return true;
}

core::BevSpec toBevSpec(const sterling::Bev& bev) {
  return core::BevSpec{bev.resolution, bev.x_min, bev.x_max, bev.half_width};
}

void setBevGeometry(const core::BevSpec& spec, sterling::Bev& bev) {
  bev.resolution = spec.resolution;
  bev.x_min = spec.x_min;
  bev.x_max = spec.x_max;
  bev.half_width = spec.half_width;
}

core::CameraInfoIntrinsics cameraIntrinsics(const sensor_msgs::CameraInfo& info, bool rectified) {
  return core::intrinsicsFromCameraInfo(info.K.data(), info.P.data(), info.D.data(), info.D.size(), rectified);
}

bool checkScan(const sensor_msgs::LaserScan& scan, int max_points, std::string& why) {
  if (!std::isfinite(scan.angle_min) || !std::isfinite(scan.angle_increment) || !std::isfinite(scan.range_min) ||
      !std::isfinite(scan.range_max) || scan.ranges.size() > static_cast<std::size_t>(max_points)) {
    why = format("malformed scan (non-finite angles or limits, or %zu > %d ranges) ignored", scan.ranges.size(),
                 max_points);
    return false;
  }
  return true;
}

core::ScanPoints scanToPoints(const sensor_msgs::LaserScan& scan, const Eigen::Isometry3d& base_from_scanner) {
  return core::scanToPoints({scan.angle_min, scan.angle_increment, scan.range_min, scan.range_max}, scan.ranges.data(),
                            scan.ranges.size(), base_from_scanner);
}

std::vector<double> packImu(const sensor_msgs::Imu& imu) {
  const auto& w = imu.angular_velocity;
  const auto& a = imu.linear_acceleration;
  const auto c = core::imuChannels({w.x, w.y, w.z}, {a.x, a.y, a.z});
  return {c.begin(), c.end()};
}

JointPacking packJointStates(const sensor_msgs::JointState& msg, const std::vector<std::string>& joints,
                             std::vector<double>& channels, std::string& why) {
  return core::packJoints(msg.name, msg.position, msg.velocity, msg.effort, joints, channels, why);
}

bool packFootStates(const sterling::FootStates& msg, std::vector<double>& channels, std::string& why) {
  std::vector<std::array<double, 3>> position;
  position.reserve(msg.position.size());
  for (const auto& p : msg.position) position.push_back({p.x, p.y, p.z});
  // float32 in the message
  const std::vector<double> mean(msg.penetration_mean.begin(), msg.penetration_mean.end());
  const std::vector<double> std(msg.penetration_std.begin(), msg.penetration_std.end());
  return core::packFeet(msg.names, position, mean, std, channels, why);
}

void toIptFeatures(const core::SpectralWindow& window, const std::vector<core::StreamWindow>& windows,
                   const ros::Time& now, sterling::IptFeatures& out) {
  if (windows.size() != window.streams().size())
    throw std::invalid_argument("toIptFeatures: " + std::to_string(windows.size()) + " windows for " +
                                std::to_string(window.streams().size()) + " streams");
  out.header.stamp = now;
  out.window = window.params().window;
  double end = 0.0;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const auto& spec = window.streams()[i];
    const auto& w = windows[i];
    const bool ok = w.status == core::WindowStatus::kOk;
    const int bins = window.binCount(static_cast<int>(i));
    out.streams.push_back(spec.name);
    out.present.push_back(ok);
    out.status.push_back(core::toString(w.status));
    out.bins.push_back(static_cast<uint32_t>(bins));
    out.channels.push_back(static_cast<uint32_t>(spec.channels));
    for (int b = 0; b < bins; ++b)
      for (int c = 0; c < spec.channels; ++c) out.psd.push_back(ok ? static_cast<float>(w.spectrum.psd(b, c)) : 0.0f);
    end = std::max(end, w.end_stamp);
  }
  if (end > 0.0) out.header.stamp = ros::Time(end);
}

}  // namespace ros_glue
}  // namespace sterling
