// core ipt_channels: which values of the robot's messages the IPT streams carry, and which messages
// are refused. The nodelet (test/ros/test_conversions.cpp) and extract (training/tests) call these.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sterling/core/ipt_channels.hpp"

using namespace sterling::core;

namespace {

struct Joints {
  std::vector<std::string> name;
  std::vector<double> position, velocity, effort;
};

// Spot's joints in reverse order plus an arm joint the IPT does not use: packing goes by name.
Joints legs() {
  Joints m{{"arm_sh0"}, {-9.0}, {-9.0}, {-9.0}};
  for (int j = 11; j >= 0; --j) {
    m.name.push_back(defaultLegJoints()[static_cast<std::size_t>(j)]);
    m.position.push_back(j);
    m.velocity.push_back(100.0 + j);
    m.effort.push_back(200.0 + j);
  }
  return m;
}

JointPacking pack(const Joints& m, std::vector<double>& v, std::string& why,
                  const std::vector<std::string>& joints = defaultLegJoints()) {
  return packJoints(m.name, m.position, m.velocity, m.effort, joints, v, why);
}

struct Feet {
  std::vector<std::string> names;
  std::vector<std::array<double, 3>> position;
  std::vector<double> mean, std;
};

Feet feet(std::size_t n) {
  Feet m;
  for (std::size_t k = 0; k < n; ++k) {
    m.position.push_back({10.0 * k + 1.0, 10.0 * k + 2.0, 10.0 * k + 3.0});
    m.mean.push_back(0.25 * k);
    m.std.push_back(0.125 * k);
  }
  return m;
}

bool pack(const Feet& m, std::vector<double>& v, std::string& why) {
  return packFeet(m.names, m.position, m.mean, m.std, v, why);
}

}  // namespace

TEST(IptChannels, CountsPerStream) {
  EXPECT_EQ(iptChannels("imu"), kImuChannels);
  EXPECT_EQ(iptChannels("legs"), 36);
  EXPECT_EQ(iptChannels("feet"), 20);
  EXPECT_EQ(iptChannels("wheels"), 0);
  EXPECT_EQ(iptChannels(""), 0);
}

TEST(IptChannels, ImuIsAngularVelocityXYAndVerticalAcceleration) {
  const auto c = imuChannels({0.1, -0.2, 9.0}, {9.0, 8.0, 9.81});
  EXPECT_EQ(c, (std::array<double, 3>{0.1, -0.2, 9.81}));
}

TEST(IptChannels, LegJointListIsChecked) {
  EXPECT_EQ(checkLegJoints(defaultLegJoints()), "");
  EXPECT_EQ(defaultLegJoints().front(), "fl_hip_x");
  EXPECT_EQ(defaultLegJoints().back(), "hr_knee");
  std::vector<std::string> j = defaultLegJoints();
  j.pop_back();
  EXPECT_EQ(checkLegJoints(j), "expected 12 distinct joint names, got 11");
  j.push_back("fl_knee");
  EXPECT_EQ(checkLegJoints(j), "joint 'fl_knee' is named twice");
  j.back() = "";
  EXPECT_EQ(checkLegJoints(j), "joint 11 is an empty name");
}

TEST(IptChannels, JointsGoByNamePositionsThenVelocitiesThenEfforts) {
  std::vector<double> v;
  std::string why;
  ASSERT_EQ(pack(legs(), v, why), JointPacking::kOk) << why;
  ASSERT_EQ(v.size(), 36u);
  for (std::size_t j = 0; j < 12; ++j) {
    EXPECT_EQ(v[j], static_cast<double>(j));
    EXPECT_EQ(v[12 + j], 100.0 + j);
    EXPECT_EQ(v[24 + j], 200.0 + j);
  }
  // Another robot's names (spot_ros's), through the joint list.
  std::vector<std::string> other;
  Joints m;
  for (int j = 0; j < 12; ++j) {
    other.push_back("joint_" + std::to_string(j));
    m.name.push_back("joint_" + std::to_string(11 - j));
    m.position.push_back(11 - j);
    m.velocity.push_back(0.0);
    m.effort.push_back(0.0);
  }
  ASSERT_EQ(pack(m, v, why, other), JointPacking::kOk) << why;
  for (std::size_t j = 0; j < 12; ++j) EXPECT_EQ(v[j], static_cast<double>(j));
}

TEST(IptChannels, JointFaultsNameTheProblem) {
  std::vector<double> v;
  std::string why;
  Joints m = legs();
  m.effort.pop_back();
  EXPECT_EQ(pack(m, v, why), JointPacking::kSizeMismatch);
  EXPECT_EQ(why, "13 names but 13 positions, 13 velocities and 12 efforts (the legs stream needs all three of every joint)");

  m = legs();
  m.name[1] = "hr_knee_renamed";  // the first of the reversed joints: hr_knee
  m.name[2] = "hr_hip_y_renamed";
  EXPECT_EQ(pack(m, v, why), JointPacking::kMissingJoint);
  EXPECT_EQ(why, "joint 'hr_hip_y' is missing (2 of 12 configured joints; the message names 'arm_sh0', "
                 "'hr_knee_renamed', 'hr_hip_y_renamed', 'hr_hip_x', ... (13 names))");
  m.effort.clear();  // names first: still the missing joint
  EXPECT_EQ(pack(m, v, why), JointPacking::kMissingJoint);
}

TEST(IptChannels, AMessageWithNoneOfTheJointsIsAnotherPublisher) {
  std::vector<double> v;
  std::string why;
  EXPECT_EQ(pack(Joints{}, v, why), JointPacking::kOtherPublisher);
  EXPECT_EQ(why, "none of the configured joints (ipt/joints, the first 'fl_hip_x') in a message naming no joint: "
                 "another publisher");
  const Joints arm{{"arm0.sh0", "arm0.sh1"}, {0.1, 0.2}, {}, {}};  // legal: no velocities or efforts
  EXPECT_EQ(pack(arm, v, why), JointPacking::kOtherPublisher);
  EXPECT_EQ(why, "none of the configured joints (ipt/joints, the first 'fl_hip_x') in a message naming 'arm0.sh0', "
                 "'arm0.sh1' (2 names): another publisher");
  EXPECT_STREQ(toString(JointPacking::kOtherPublisher), "other_publisher");
}

TEST(IptChannels, FeetInMessageOrderOrByName) {
  std::vector<double> v;
  std::string why;
  ASSERT_TRUE(pack(feet(4), v, why)) << why;
  ASSERT_EQ(v.size(), static_cast<std::size_t>(kFootChannels));
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(v[5 * k + 0], 10.0 * k + 1.0);
    EXPECT_EQ(v[5 * k + 1], 10.0 * k + 2.0);
    EXPECT_EQ(v[5 * k + 2], 10.0 * k + 3.0);
    EXPECT_EQ(v[5 * k + 3], 0.25 * k);
    EXPECT_EQ(v[5 * k + 4], 0.125 * k);
  }
  Feet m = feet(4);
  m.names = {"rear_right", "front_left", "front_right", "rear_left"};
  ASSERT_TRUE(pack(m, v, why)) << why;
  const std::size_t from[4] = {1, 2, 3, 0};  // channel foot f comes from message entry from[f]
  for (std::size_t f = 0; f < 4; ++f) {
    EXPECT_EQ(v[5 * f + 0], 10.0 * from[f] + 1.0);
    EXPECT_EQ(v[5 * f + 4], 0.125 * from[f]);
  }
}

TEST(IptChannels, FootFaultsNameTheProblem) {
  std::vector<double> v;
  std::string why;
  EXPECT_FALSE(pack(feet(3), v, why));
  EXPECT_EQ(why, "expected 4 feet, got 3 positions, 3 penetration means and 3 penetration stds");
  Feet m = feet(4);
  m.std.pop_back();
  EXPECT_FALSE(pack(m, v, why));
  EXPECT_EQ(why, "expected 4 feet, got 4 positions, 4 penetration means and 3 penetration stds");
  m = feet(4);
  m.names = {"rear_right", "front_left", "front_left", "rear_left"};
  EXPECT_FALSE(pack(m, v, why));
  EXPECT_EQ(why, "feet named rear_right, front_left, front_left, rear_left; expected front_left, front_right, rear_left, "
                 "rear_right");
  m.names = {"fl", "fr", "rl", "rr"};
  EXPECT_FALSE(pack(m, v, why));
  m.names = {"front_left", "front_right", "rear_left"};
  EXPECT_FALSE(pack(m, v, why));
}
