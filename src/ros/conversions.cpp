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

int iptChannels(const std::string& stream) {
  return stream == "imu" ? kImuChannels : stream == "legs" ? kLegChannels : stream == "feet" ? kFootChannels : 0;
}

std::vector<double> packImu(const sensor_msgs::Imu& imu) {
  return {imu.angular_velocity.x, imu.angular_velocity.y, imu.linear_acceleration.z};
}

JointPacking packJointStates(const sensor_msgs::JointState& msg, const std::vector<std::string>& joints,
                             std::vector<double>& channels, std::string& why) {
  const std::size_t n = msg.name.size(), m = joints.size();
  std::vector<std::size_t> index(m);
  std::size_t found = 0;
  const std::string* missing = nullptr;
  for (std::size_t j = 0; j < m; ++j) {
    const auto it = std::find(msg.name.begin(), msg.name.end(), joints[j]);
    if (it == msg.name.end()) {
      if (!missing) missing = &joints[j];
      continue;
    }
    index[j] = static_cast<std::size_t>(it - msg.name.begin());
    ++found;
  }
  if (m > 0 && found == 0) {
    why = format("none of the configured joints (%zu names, the first '%s'): another publisher", n,
                 n ? msg.name[0].c_str() : "");
    return JointPacking::kOtherPublisher;
  }
  if (missing) {
    why = format("joint '%s' is missing", missing->c_str());
    return JointPacking::kMissingJoint;
  }
  if (msg.position.size() != n || msg.velocity.size() != n || msg.effort.size() != n) {
    why = format("%zu names but %zu/%zu/%zu positions/velocities/efforts", n, msg.position.size(), msg.velocity.size(),
                 msg.effort.size());
    return JointPacking::kSizeMismatch;
  }
  channels.assign(3 * m, 0.0);
  for (std::size_t j = 0; j < m; ++j) {
    const std::size_t k = index[j];
    channels[j] = msg.position[k];
    channels[m + j] = msg.velocity[k];
    channels[2 * m + j] = msg.effort[k];
  }
  return JointPacking::kOk;
}

const char* const kFootNames[kFeet] = {"front_left", "front_right", "rear_left", "rear_right"};

bool packFootStates(const sterling::FootStates& msg, std::vector<double>& channels, std::string& why) {
  const std::size_t feet = static_cast<std::size_t>(kFeet);
  if (msg.position.size() != feet || msg.penetration_mean.size() != feet || msg.penetration_std.size() != feet) {
    why = format("expected %d feet, got %zu positions", kFeet, msg.position.size());
    return false;
  }
  std::size_t order[kFeet] = {0, 1, 2, 3};
  if (!msg.names.empty()) {
    bool ok = msg.names.size() == feet;
    for (std::size_t f = 0; ok && f < feet; ++f) {
      const auto it = std::find(msg.names.begin(), msg.names.end(), kFootNames[f]);
      ok = it != msg.names.end() && std::count(msg.names.begin(), msg.names.end(), kFootNames[f]) == 1;
      if (ok) order[f] = static_cast<std::size_t>(it - msg.names.begin());
    }
    if (!ok) {
      why = "feet named";
      for (std::size_t k = 0; k < msg.names.size(); ++k) why += (k ? ", " : " ") + msg.names[k];
      why += "; expected front_left, front_right, rear_left, rear_right";
      return false;
    }
  }
  channels.clear();
  channels.reserve(static_cast<std::size_t>(kFootChannels));
  for (std::size_t f = 0; f < feet; ++f) {
    const std::size_t k = order[f];
    channels.insert(channels.end(), {msg.position[k].x, msg.position[k].y, msg.position[k].z, msg.penetration_mean[k],
                                     msg.penetration_std[k]});
  }
  return true;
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
