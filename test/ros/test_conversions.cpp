// ros_glue conversions (sterling/ros/conversions.hpp): ROS messages <-> core types, no roscore.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sterling/core/navigator.hpp"
#include "sterling/ros/conversions.hpp"

using namespace sterling;
using namespace sterling::ros_glue;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// 4 rows x 3 columns of 0.5 m (rows != cols, so a transposed layout cannot pass), one cell unseen
// and one invalid; costs (row * cols + col) / 20 are exact in 0..100 after rounding.
core::TerrainCostmap smallCostmap() {
  core::TerrainCostmap m;
  m.bev = core::BevSpec{128.0, 3.0, 5.0, 0.75};
  m.rows = 4;
  m.cols = 3;
  m.cell_m = 0.5;
  m.cost.resize(12);
  for (int i = 0; i < 12; ++i) m.cost[static_cast<std::size_t>(i)] = static_cast<float>(i) / 20.0f;
  m.cost[4] = core::TerrainCostmap::kUnseen;  // row 1, col 1
  m.cost[7] = 1.5f;                           // row 2, col 1: not a cost, published as unseen
  return m;
}

std_msgs::Header header(const std::string& frame, double stamp) {
  std_msgs::Header h;
  h.frame_id = frame;
  h.stamp = ros::Time(stamp);
  h.seq = 7;
  return h;
}

geometry_msgs::Quaternion yawQuaternion(double yaw) {
  geometry_msgs::Quaternion q;
  q.w = std::cos(yaw / 2.0);
  q.z = std::sin(yaw / 2.0);
  return q;
}

sensor_msgs::LaserScan scan(std::vector<float> ranges) {
  sensor_msgs::LaserScan s;
  s.header.frame_id = "laser";
  s.angle_min = static_cast<float>(-M_PI / 2.0);
  s.angle_increment = static_cast<float>(M_PI / 4.0);
  s.angle_max = s.angle_min + s.angle_increment * static_cast<float>(ranges.size() - 1);
  s.range_min = 0.1f;
  s.range_max = 10.0f;
  s.ranges = std::move(ranges);
  return s;
}

const std::vector<std::string> kJoints{"fl_hip_x", "fl_hip_y", "fl_knee", "fr_hip_x", "fr_hip_y", "fr_knee",
                                       "hl_hip_x", "hl_hip_y", "hl_knee", "hr_hip_x", "hr_hip_y", "hr_knee"};

// The joints in reverse order plus one the IPT does not use: packing goes by name, not position.
sensor_msgs::JointState jointStates() {
  sensor_msgs::JointState m;
  m.name.push_back("arm_sh0");
  m.position.push_back(-9.0);
  m.velocity.push_back(-9.0);
  m.effort.push_back(-9.0);
  for (int j = 11; j >= 0; --j) {
    m.name.push_back(kJoints[static_cast<std::size_t>(j)]);
    m.position.push_back(j);
    m.velocity.push_back(100.0 + j);
    m.effort.push_back(200.0 + j);
  }
  return m;
}

sterling::FootStates footStates(std::size_t feet) {
  sterling::FootStates m;
  for (std::size_t k = 0; k < feet; ++k) {
    geometry_msgs::Point p;
    p.x = 10.0 * k + 1.0;
    p.y = 10.0 * k + 2.0;
    p.z = 10.0 * k + 3.0;
    m.position.push_back(p);
    m.penetration_mean.push_back(0.25f * k);
    m.penetration_std.push_back(0.125f * k);
  }
  return m;
}

}  // namespace

TEST(Conversions, PosesAsSe2) {
  geometry_msgs::Pose p;
  p.position.x = 1.5;
  p.position.y = -2.0;
  p.position.z = 9.0;  // ignored: the plane only
  p.orientation = yawQuaternion(0.7);
  const core::Pose2D a = toPose2D(p);
  EXPECT_DOUBLE_EQ(a.x, 1.5);
  EXPECT_DOUBLE_EQ(a.y, -2.0);
  EXPECT_NEAR(a.theta, 0.7, 1e-12);

  geometry_msgs::Transform t;
  t.translation.x = -3.0;
  t.translation.y = 4.0;
  t.rotation = yawQuaternion(-2.5);
  const core::Pose2D b = toPose2D(t);
  EXPECT_DOUBLE_EQ(b.x, -3.0);
  EXPECT_DOUBLE_EQ(b.y, 4.0);
  EXPECT_NEAR(b.theta, -2.5, 1e-12);
}

TEST(Conversions, OccupancyGridOfACostmapHasTheCoreLayout) {
  const core::TerrainCostmap map = smallCostmap();
  nav_msgs::OccupancyGrid grid;
  toOccupancyGrid(map, header("base_link", 12.5), grid);
  EXPECT_EQ(grid.header.frame_id, "base_link");
  EXPECT_EQ(grid.header.seq, 7u);
  EXPECT_EQ(grid.header.stamp, ros::Time(12.5));
  EXPECT_EQ(grid.info.map_load_time, ros::Time(12.5));
  EXPECT_FLOAT_EQ(grid.info.resolution, 0.5f);
  EXPECT_EQ(grid.info.width, 4u);   // grid x = the BEV's x: one cell per costmap row
  EXPECT_EQ(grid.info.height, 3u);  // grid y = the BEV's y: one cell per costmap column
  // The corner (x_max - rows * cell, half_width - cols * cell), not rotated.
  EXPECT_DOUBLE_EQ(grid.info.origin.position.x, 3.0);
  EXPECT_DOUBLE_EQ(grid.info.origin.position.y, -0.75);
  EXPECT_DOUBLE_EQ(grid.info.origin.position.z, 0.0);
  EXPECT_DOUBLE_EQ(grid.info.origin.orientation.w, 1.0);
  EXPECT_DOUBLE_EQ(grid.info.origin.orientation.z, 0.0);
  ASSERT_EQ(grid.data.size(), 12u);
  // Row-major with x fastest: cell (ix, iy) at iy * width + ix is costmap row rows-1-ix (x grows
  // towards the far edge), column cols-1-iy (y grows to the left).
  for (int iy = 0; iy < 3; ++iy)
    for (int ix = 0; ix < 4; ++ix) {
      const int row = 3 - ix, col = 2 - iy;
      const int k = row * 3 + col;
      const int8_t expected = (k == 4 || k == 7) ? -1 : static_cast<int8_t>(5 * k);
      EXPECT_EQ(grid.data[static_cast<std::size_t>(iy * 4 + ix)], expected) << "ix " << ix << " iy " << iy;
      // and geometrically: the cell's centre is where the costmap answers with that cost
      const double x = 3.0 + (ix + 0.5) * 0.5, y = -0.75 + (iy + 0.5) * 0.5;
      const float c = map.at(x, y);
      if (expected < 0)
        EXPECT_TRUE(c < 0.0f || c > 1.0f);
      else
        EXPECT_NEAR(c, expected / 100.0, 1e-6);
    }
  EXPECT_EQ(grid.data[0], 5 * 11);  // the near right corner: row 3, col 2
}

TEST(Conversions, OccupancyGridRoundTripsThroughTheNavigatorsCostGrid) {
  const core::TerrainCostmap map = smallCostmap();
  nav_msgs::OccupancyGrid grid;
  toOccupancyGrid(map, header("base_link", 1.0), grid);
  OccupancyGridView view;
  std::string why;
  ASSERT_TRUE(viewOccupancyGrid(grid, view, why)) << why;
  EXPECT_DOUBLE_EQ(view.origin.x, 3.0);
  EXPECT_DOUBLE_EQ(view.origin.y, -0.75);
  EXPECT_DOUBLE_EQ(view.origin.theta, 0.0);
  EXPECT_DOUBLE_EQ(view.resolution, 0.5);
  EXPECT_EQ(view.width, 4);
  EXPECT_EQ(view.height, 3);
  EXPECT_EQ(view.data, grid.data.data());  // a view, not a copy
  EXPECT_EQ(view.size, 12u);

  // Into the core grid (origin in base_link at the odometry pose), and back out by position: the
  // navigator's cost at every point is the costmap's, to the 1/100 of the occupancy cells.
  core::Navigator nav;
  const core::Pose2D base{2.0, -1.0, 0.4};
  ASSERT_TRUE(nav.odometry(1.0, base, 0.0, 1.0).accepted());
  const core::InputReport r = nav.costmapFromOccupancy(view.origin, false, view.resolution, view.width, view.height,
                                                       view.data, view.size, 1.0, 1.0);
  ASSERT_TRUE(r.accepted()) << r.message;
  for (int row = 0; row < map.rows; ++row)
    for (int col = 0; col < map.cols; ++col) {
      double x, y;
      map.cellCentre(row, col, x, y);
      const float c = map.cost[static_cast<std::size_t>(row * map.cols + col)];
      if (c >= 0.0f && c <= 1.0f)
        EXPECT_NEAR(nav.costAtBase(x, y), c, 0.005) << "row " << row << " col " << col;
      else
        EXPECT_LT(nav.costAtBase(x, y), 0.0) << "row " << row << " col " << col;
    }
  EXPECT_LT(nav.costAtBase(5.25, 0.0), 0.0);  // beyond the far edge
  EXPECT_LT(nav.costAtBase(2.75, 0.0), 0.0);  // before the near edge

  // The same grid published in another frame: its origin placed by a transform (as the planner
  // does with tf) lands the cells where the base_link grid had them.
  geometry_msgs::Transform odom_from_base;
  odom_from_base.translation.x = base.x;
  odom_from_base.translation.y = base.y;
  odom_from_base.rotation = yawQuaternion(base.theta);
  core::Navigator nav2;
  ASSERT_TRUE(nav2.odometry(1.0, base, 0.0, 1.0).accepted());
  const core::Pose2D in_odom = toPose2D(odom_from_base).compose(view.origin);
  ASSERT_TRUE(nav2.costmapFromOccupancy(in_odom, true, view.resolution, view.width, view.height, view.data, view.size,
                                        1.0, 1.0)
                  .accepted());
  for (int row = 0; row < map.rows; ++row)
    for (int col = 0; col < map.cols; ++col) {
      double x, y;
      map.cellCentre(row, col, x, y);
      EXPECT_NEAR(nav2.costAtBase(x, y), nav.costAtBase(x, y), 1e-9);
    }
}

TEST(Conversions, OccupancyGridViewRefusesANonUnitOriginQuaternion) {
  nav_msgs::OccupancyGrid grid;
  toOccupancyGrid(smallCostmap(), header("base_link", 1.0), grid);
  OccupancyGridView view;
  std::string why;

  grid.info.origin.orientation.w = 1.04;  // within 1 +- 0.05: accepted as it is
  EXPECT_TRUE(viewOccupancyGrid(grid, view, why));

  grid.info.origin.orientation.w = 0.0;  // all zero: the default of a hand-made message
  EXPECT_FALSE(viewOccupancyGrid(grid, view, why));
  EXPECT_EQ(why, "costmap origin orientation has quaternion norm 0; ignored");

  grid.info.origin.orientation.w = 1.06;
  EXPECT_FALSE(viewOccupancyGrid(grid, view, why));
  EXPECT_EQ(why, "costmap origin orientation has quaternion norm 1.06; ignored");

  grid.info.origin.orientation.w = kNaN;
  EXPECT_FALSE(viewOccupancyGrid(grid, view, why));
  EXPECT_EQ(why, "costmap origin orientation has quaternion norm nan; ignored");
}

TEST(Conversions, OccupancyGridViewClampsHugeSizesAndLeavesTheirCheckToTheCore) {
  nav_msgs::OccupancyGrid grid;
  toOccupancyGrid(smallCostmap(), header("base_link", 1.0), grid);
  grid.info.width = 0xFFFFFFFFu;
  grid.info.height = 1u << 31;
  OccupancyGridView view;
  std::string why;
  ASSERT_TRUE(viewOccupancyGrid(grid, view, why));
  EXPECT_EQ(view.width, 1 << 30);
  EXPECT_EQ(view.height, 1 << 30);
  EXPECT_EQ(view.size, 12u);
  core::Navigator nav;
  nav.odometry(1.0, core::Pose2D{}, 0.0, 1.0);
  EXPECT_FALSE(nav.costmapFromOccupancy(view.origin, false, view.resolution, view.width, view.height, view.data,
                                        view.size, 1.0, 1.0)
                   .accepted());
}

TEST(Conversions, BevGeometryBothWays) {
  const core::BevSpec spec{64.0, 0.8, 4.8, 2.0};
  sterling::Bev bev;
  setBevGeometry(spec, bev);
  EXPECT_DOUBLE_EQ(bev.resolution, 64.0);
  EXPECT_DOUBLE_EQ(bev.x_min, 0.8);
  EXPECT_DOUBLE_EQ(bev.x_max, 4.8);
  EXPECT_DOUBLE_EQ(bev.half_width, 2.0);
  const core::BevSpec back = toBevSpec(bev);
  EXPECT_DOUBLE_EQ(back.resolution, spec.resolution);
  EXPECT_DOUBLE_EQ(back.x_min, spec.x_min);
  EXPECT_DOUBLE_EQ(back.x_max, spec.x_max);
  EXPECT_DOUBLE_EQ(back.half_width, spec.half_width);
  bev.x_max = kNaN;  // taken as sent: validating is the receiver's job
  EXPECT_TRUE(std::isnan(toBevSpec(bev).x_max));
}

TEST(Conversions, CameraIntrinsicsAreRowMajorFromPWhenSetElseK) {
  sensor_msgs::CameraInfo info;
  for (std::size_t i = 0; i < 9; ++i) info.K[i] = static_cast<double>(i + 1);
  core::CameraInfoIntrinsics in = cameraIntrinsics(info, true);  // P all zeros (some drivers): K
  EXPECT_FALSE(in.from_P);
  EXPECT_EQ(in.K(0, 0), 1.0);
  EXPECT_EQ(in.K(0, 2), 3.0);
  EXPECT_EQ(in.K(1, 0), 4.0);
  EXPECT_EQ(in.K(2, 2), 9.0);
  EXPECT_FALSE(in.distorted);
  // A rectified camera: P = [K' | 0] with K' other than K, and the raw lens' distortion in D.
  info.P = {300.0, 0.0, 320.0, 0.0, 0.0, 310.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0};
  info.D = {-0.2, 0.05, 0.0, 0.0, 0.0};
  in = cameraIntrinsics(info, true);
  EXPECT_TRUE(in.from_P);
  EXPECT_EQ(in.K(0, 0), 300.0);
  EXPECT_EQ(in.K(1, 1), 310.0);
  EXPECT_EQ(in.K(0, 2), 320.0);
  EXPECT_EQ(in.K(1, 2), 240.0);
  EXPECT_EQ(in.K(2, 2), 1.0);
  EXPECT_TRUE(in.distorted);
  EXPECT_FALSE(cameraIntrinsics(info, false).from_P);  // a raw image: K
  EXPECT_EQ(cameraIntrinsics(info, false).K(0, 0), 1.0);
  info.D.assign(5, 0.0);
  EXPECT_FALSE(cameraIntrinsics(info, true).distorted);
}

TEST(Conversions, ScanCheckRefusesNonFiniteGeometryAndTooManyRanges) {
  std::string why;
  EXPECT_TRUE(checkScan(scan({1.0f, 2.0f}), 2, why));  // max_points itself is allowed
  EXPECT_FALSE(checkScan(scan({1.0f, 2.0f, 3.0f}), 2, why));
  EXPECT_EQ(why, "malformed scan (non-finite angles or limits, or 3 > 2 ranges) ignored");

  sensor_msgs::LaserScan s = scan({1.0f});
  s.angle_min = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(checkScan(s, 1000, why));
  EXPECT_EQ(why, "malformed scan (non-finite angles or limits, or 1 > 1000 ranges) ignored");
  s = scan({1.0f});
  s.angle_increment = kInf;
  EXPECT_FALSE(checkScan(s, 1000, why));
  s = scan({1.0f});
  s.range_min = -kInf;
  EXPECT_FALSE(checkScan(s, 1000, why));
  s = scan({1.0f});
  s.range_max = kInf;  // REP 117 allows nothing of the kind for the limits
  EXPECT_FALSE(checkScan(s, 1000, why));
  s = scan({1.0f});
  s.angle_max = kInf;  // not used: the beam angles come from angle_min and angle_increment
  EXPECT_TRUE(checkScan(s, 1000, why));
}

TEST(Conversions, ScanPointsFollowRep117) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  //                             k: 0     1    2     3     4      5     6      7      8
  const sensor_msgs::LaserScan s = scan({1.0f, nan, kInf, -kInf, 0.05f, 0.1f, 10.0f, 10.5f, -1.0f});
  const core::ScanPoints out = scanToPoints(s, Eigen::Isometry3d::Identity());
  // Kept: k = 0, k = 3 (-inf: too close, at range_min), and the limits themselves (k = 5 at
  // range_min, k = 6 at range_max); k = 2 is a free ray; NaN and out-of-limit ranges measured nothing.
  ASSERT_EQ(out.points.size(), 4u);
  EXPECT_EQ(out.too_close, 1u);
  EXPECT_EQ(out.free_rays, 1u);
  EXPECT_EQ(out.invalid, 4u);
  auto beam = [&s](std::size_t k, double r) {
    const double a = s.angle_min + k * s.angle_increment;  // float arithmetic, as in the planner
    return Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
  };
  EXPECT_TRUE(out.points[0].isApprox(beam(0, 1.0f), 1e-12));
  EXPECT_NEAR(out.points[0].y(), -1.0, 1e-6);  // angle_min = -90 deg
  EXPECT_TRUE(out.points[1].isApprox(beam(3, s.range_min), 1e-12));
  EXPECT_TRUE(out.points[2].isApprox(beam(5, 0.1f), 1e-12));
  EXPECT_NEAR(out.points[2].x(), -0.1 * std::sqrt(0.5), 1e-7);  // +135 deg
  EXPECT_NEAR(out.points[2].y(), 0.1 * std::sqrt(0.5), 1e-7);
  EXPECT_TRUE(out.points[3].isApprox(beam(6, 10.0f), 1e-12));
  EXPECT_NEAR(out.points[3].x(), -10.0, 1e-5);  // +180 deg
  EXPECT_NEAR(out.points[3].y(), 0.0, 1e-5);
}

TEST(Conversions, ScanPointsAreInTheFrameTheTransformMapsInto) {
  const sensor_msgs::LaserScan s = scan({2.0f, 2.0f, 2.0f});  // -90, -45, 0 deg
  // A scanner 0.3 m ahead and 0.5 m up, mounted upside down (rolled by pi): its y is base_link's -y.
  Eigen::Isometry3d base_from_scanner = Eigen::Isometry3d::Identity();
  base_from_scanner.translate(Eigen::Vector3d(0.3, 0.0, 0.5));
  base_from_scanner.rotate(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  const std::vector<Eigen::Vector2d> pts = scanToPoints(s, base_from_scanner).points;
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_NEAR(pts[0].x(), 0.3, 1e-6);
  EXPECT_NEAR(pts[0].y(), 2.0, 1e-6);
  EXPECT_NEAR(pts[2].x(), 2.3, 1e-6);
  EXPECT_NEAR(pts[2].y(), 0.0, 1e-6);

  Eigen::Isometry3d broken = Eigen::Isometry3d::Identity();
  broken.translation().x() = kNaN;
  const core::ScanPoints none = scanToPoints(s, broken);
  EXPECT_TRUE(none.points.empty());  // non-finite points are dropped, not passed on
  EXPECT_FALSE(none.informative());
}

// The packing rules are core::ipt_channels' (test/core/test_ipt_channels.cpp); these check that the
// messages' fields reach them.
TEST(Conversions, ImuPacking) {
  sensor_msgs::Imu m;
  m.angular_velocity.x = 0.1;
  m.angular_velocity.y = -0.2;
  m.angular_velocity.z = 9.0;  // not used
  m.linear_acceleration.x = 9.0;
  m.linear_acceleration.z = 9.81;
  EXPECT_EQ(packImu(m), (std::vector<double>{0.1, -0.2, 9.81}));
}

TEST(Conversions, JointStatePackingGoesByName) {
  std::vector<double> v;
  std::string why;
  ASSERT_EQ(packJointStates(jointStates(), kJoints, v, why), JointPacking::kOk) << why;
  ASSERT_EQ(v.size(), 36u);
  for (std::size_t j = 0; j < 12; ++j) {
    EXPECT_EQ(v[j], static_cast<double>(j));          // positions
    EXPECT_EQ(v[12 + j], 100.0 + j);                  // velocities
    EXPECT_EQ(v[24 + j], 200.0 + j);                  // efforts
  }
  sensor_msgs::JointState m = jointStates();
  m.effort.pop_back();
  EXPECT_EQ(packJointStates(m, kJoints, v, why), JointPacking::kSizeMismatch);
  sensor_msgs::JointState arm;
  arm.name = {"arm0.sh0", "arm0.sh1"};
  arm.position = {0.1, 0.2};
  EXPECT_EQ(packJointStates(arm, kJoints, v, why), JointPacking::kOtherPublisher);
}

TEST(Conversions, FootStatePacking) {
  std::vector<double> v;
  std::string why;
  sterling::FootStates m = footStates(4);
  m.names = {"rear_right", "front_left", "front_right", "rear_left"};
  ASSERT_TRUE(packFootStates(m, v, why)) << why;
  ASSERT_EQ(v.size(), 20u);
  const std::size_t from[4] = {1, 2, 3, 0};  // channel foot f comes from message entry from[f]
  for (std::size_t f = 0; f < 4; ++f) {
    EXPECT_EQ(v[5 * f + 0], 10.0 * from[f] + 1.0);
    EXPECT_EQ(v[5 * f + 1], 10.0 * from[f] + 2.0);
    EXPECT_EQ(v[5 * f + 2], 10.0 * from[f] + 3.0);
    EXPECT_EQ(v[5 * f + 3], 0.25 * from[f]);   // float32 in the message: exact for these
    EXPECT_EQ(v[5 * f + 4], 0.125 * from[f]);
  }
  m = footStates(4);
  m.penetration_std.pop_back();
  EXPECT_FALSE(packFootStates(m, v, why));
  EXPECT_EQ(why, "expected 4 feet, got 4 positions, 4 penetration means and 3 penetration stds");
}

TEST(Conversions, PackedChannelsFitTheSpectralWindowsStreams) {
  core::SpectralWindow w({{"imu", 100.0, iptChannels("imu"), 0},
                          {"legs", 25.0, iptChannels("legs"), 0},
                          {"feet", 25.0, iptChannels("feet"), 0}});
  std::vector<double> legs, feet;
  std::string why;
  ASSERT_EQ(packJointStates(jointStates(), kJoints, legs, why), JointPacking::kOk);
  ASSERT_TRUE(packFootStates(footStates(4), feet, why));
  sensor_msgs::Imu imu;
  const std::vector<double> v = packImu(imu);
  using R = core::SpectralWindow::PushResult;
  EXPECT_EQ(w.push(w.streamIndex("imu"), 1.0, v.data(), v.size()), R::kAccepted);
  EXPECT_EQ(w.push(w.streamIndex("legs"), 1.0, legs.data(), legs.size()), R::kAccepted);
  EXPECT_EQ(w.push(w.streamIndex("feet"), 1.0, feet.data(), feet.size()), R::kAccepted);
}

TEST(Conversions, IptFeaturesPackEveryStreamsBinsTimesChannels) {
  core::SpectralWindow w({{"imu", 100.0, 3, 5}, {"legs", 25.0, 36, 0}});
  {
    sterling::IptFeatures out;
    toIptFeatures(w, w.windows(50.0), ros::Time(50.0), out);  // nothing pushed yet
    EXPECT_EQ(out.header.stamp, ros::Time(50.0));
    EXPECT_EQ(out.present, (std::vector<uint8_t>{0, 0}));
    EXPECT_EQ(out.status, (std::vector<std::string>{"no_data", "no_data"}));
  }
  // 3 s of IMU at 100 Hz, three different sinusoids; no joint states.
  for (int k = 0; k <= 300; ++k) {
    const double t = 10.0 + k / 100.0;
    const double v[3] = {std::sin(2 * M_PI * 5 * t), std::cos(2 * M_PI * 12 * t), 9.81 + 0.1 * std::sin(2 * M_PI * 30 * t)};
    ASSERT_EQ(w.push(0, t, v, 3), core::SpectralWindow::PushResult::kAccepted);
  }
  const std::vector<core::StreamWindow> ws = w.windows(13.0);
  ASSERT_EQ(ws[0].status, core::WindowStatus::kOk) << ws[0].message;
  sterling::IptFeatures out;
  toIptFeatures(w, ws, ros::Time(13.05), out);
  EXPECT_EQ(out.header.stamp, ros::Time(ws[0].end_stamp));  // the window's end, not the clock
  EXPECT_DOUBLE_EQ(out.window, w.params().window);
  EXPECT_EQ(out.streams, (std::vector<std::string>{"imu", "legs"}));
  EXPECT_EQ(out.present, (std::vector<uint8_t>{1, 0}));
  EXPECT_EQ(out.status, (std::vector<std::string>{"ok", "no_data"}));
  const uint32_t leg_bins = static_cast<uint32_t>(w.binCount(1));
  EXPECT_EQ(out.bins, (std::vector<uint32_t>{5, leg_bins}));
  EXPECT_EQ(out.channels, (std::vector<uint32_t>{3, 36}));
  ASSERT_EQ(out.psd.size(), 5u * 3u + leg_bins * 36u);
  for (int b = 0; b < 5; ++b)
    for (int c = 0; c < 3; ++c)  // bins x channels, row-major
      EXPECT_EQ(out.psd[static_cast<std::size_t>(b * 3 + c)], static_cast<float>(ws[0].spectrum.psd(b, c)));
  for (std::size_t i = 15; i < out.psd.size(); ++i) EXPECT_EQ(out.psd[i], 0.0f);  // absent stream: zeros

  std::vector<core::StreamWindow> one(ws.begin(), ws.begin() + 1);
  EXPECT_THROW(toIptFeatures(w, one, ros::Time(13.05), out), std::invalid_argument);
}
