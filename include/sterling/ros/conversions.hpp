// The one place where ROS messages become core types and back; every nodelet calls these instead of
// keeping its own copy. ROS glue (message headers, tf2's quaternion reading) but no node handle, no
// clock and no logging, so it runs without a roscore (test/ros/test_conversions.cpp). A check that
// can fail returns false (or a fault) with the reason in `why`; the nodelet logs it at its own
// throttled call site, naming the topic, so each fault keeps its own throttle.
#pragma once

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/LaserScan.h>
#include <std_msgs/Header.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sterling/Bev.h"
#include "sterling/FootStates.h"
#include "sterling/IptFeatures.h"
#include "sterling/core/camera_model.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/ipt_channels.hpp"
#include "sterling/core/laser_scan.hpp"
#include "sterling/core/se2.hpp"
#include "sterling/core/spectral_window.hpp"

namespace sterling {
namespace ros_glue {

// --- SE(2) poses -------------------------------------------------------------------------------

/// (x, y, yaw) of a pose in the plane; yaw as tf2::getYaw reads the quaternion (not checked or
/// normalised here: callers that take untrusted orientations check the norm first).
core::Pose2D toPose2D(const geometry_msgs::Pose& pose);
/// Same for a transform (e.g. a tf lookup): the child frame's pose in the parent frame.
core::Pose2D toPose2D(const geometry_msgs::Transform& transform);

// --- the terrain costmap as nav_msgs/OccupancyGrid ---------------------------------------------

/// The costmap nodelet's OccupancyGrid of a costmap: header as given (the BEV's), map_load_time its
/// stamp, cells and origin as core::toOccupancy lays them out (0..100, -1 unseen; origin the grid's
/// corner in header.frame_id, identity orientation).
void toOccupancyGrid(const core::TerrainCostmap& map, const std_msgs::Header& header, nav_msgs::OccupancyGrid& grid);

/// An OccupancyGrid as core::Navigator::costmapFromOccupancy takes it; `data` points into the
/// message, which must outlive the view.
struct OccupancyGridView {
  core::Pose2D origin;       ///< the grid's corner in the message's frame (m, rad)
  double resolution = 0.0;   ///< m per cell, as sent (the core checks it)
  int width = 0;             ///< cells along the grid's x, clamped to 2^30 so that int cannot wrap;
  int height = 0;            ///< the core refuses grids anywhere near that large
  const int8_t* data = nullptr;
  std::size_t size = 0;      ///< cells in `data` (the core checks it against width * height)
};
/// False, with the fault in `why`, when the origin orientation is not a unit quaternion (norm
/// 1 +- 0.05, finite): its yaw would place the grid anywhere. Sizes and cell values are left to
/// the core, which reports them itself.
bool viewOccupancyGrid(const nav_msgs::OccupancyGrid& grid, OccupancyGridView& view, std::string& why);

// --- sterling/Bev geometry ---------------------------------------------------------------------

/// The BEV's ground region as sent, not validated (BevSpec::validate is the receiver's check).
core::BevSpec toBevSpec(const sterling::Bev& bev);
/// Writes the ground region into the message (resolution, x_min, x_max, half_width).
void setBevGeometry(const core::BevSpec& spec, sterling::Bev& bev);

// --- camera intrinsics -------------------------------------------------------------------------

/// The intrinsics of a camera_info's image by core::intrinsicsFromCameraInfo (a rectified image:
/// P's left 3 x 3 when set, else K; a raw image: K; row-major in the message), not checked.
core::CameraInfoIntrinsics cameraIntrinsics(const sensor_msgs::CameraInfo& info, bool rectified);

// --- sensor_msgs/LaserScan -> obstacle points --------------------------------------------------

/// False, with the fault in `why`, when the scan's angles or range limits are not finite or it has
/// more than `max_points` ranges: such a scan is dropped whole, before any transform is looked up.
bool checkScan(const sensor_msgs::LaserScan& scan, int max_points, std::string& why);
/// The scan's ranges as points in the frame `base_from_scanner` maps into (m), through
/// core::scanToPoints (REP 117: +inf a free ray, -inf an obstacle at range_min, NaN and ranges
/// outside [range_min, range_max] no measurement; a point the transform makes non-finite is
/// dropped). Beam k points at angle_min + k * angle_increment.
core::ScanPoints scanToPoints(const sensor_msgs::LaserScan& scan, const Eigen::Isometry3d& base_from_scanner);

// --- IPT channel packing: messages -> the SpectralWindow's channels ----------------------------
// The selection and order are core::ipt_channels.hpp's, which the offline extraction calls too
// (training/sterling/data/extract.py through sterling._core); these only unpack the messages.

using core::iptChannels;
using core::JointPacking;
using core::kFeet;
using core::kFootChannels;
using core::kFootNames;
using core::kImuChannels;
using core::kLegChannels;
using core::kLegJoints;

/// kImuChannels values of an IMU message (core::imuChannels).
std::vector<double> packImu(const sensor_msgs::Imu& imu);

/// core::packJoints on the message's names, positions, velocities and efforts.
JointPacking packJointStates(const sensor_msgs::JointState& msg, const std::vector<std::string>& joints,
                             std::vector<double>& channels, std::string& why);

/// core::packFeet on the message's names, positions, penetration means and stds.
bool packFootStates(const sterling::FootStates& msg, std::vector<double>& channels, std::string& why);

// --- IPT spectra -> sterling/IptFeatures -------------------------------------------------------

/// Fills `out` from `windows` (window.windows(t), in stream order): per stream its name, status,
/// bin and channel counts, and its PSD bins x channels row-major, all concatenated (zeros for a
/// stream whose window is not ok). header.stamp is the latest end_stamp of the windows, or `now`
/// when none is positive. @throws std::invalid_argument unless there is one window per stream.
void toIptFeatures(const core::SpectralWindow& window, const std::vector<core::StreamWindow>& windows,
                   const ros::Time& now, sterling::IptFeatures& out);

}  // namespace ros_glue
}  // namespace sterling
