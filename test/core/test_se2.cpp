#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sterling/core/se2.hpp"

using sterling::core::Pose2D;
using sterling::core::wrapAngle;
using sterling::core::yawFromQuaternion;

TEST(Pose2D, ComposeWithInverseIsIdentity) {
  const Pose2D p{1.5, -2.0, 2.7};
  const Pose2D i = p.compose(p.inverse());
  EXPECT_NEAR(i.x, 0.0, 1e-12);
  EXPECT_NEAR(i.y, 0.0, 1e-12);
  EXPECT_NEAR(i.theta, 0.0, 1e-12);
}

TEST(Pose2D, MatrixMatchesCompose) {
  const Pose2D a{1.0, 2.0, 0.5}, b{-0.3, 0.8, -1.2};
  const Eigen::Matrix3d m = a.matrix() * b.matrix();
  const Pose2D c = a.compose(b);
  EXPECT_TRUE(m.isApprox(c.matrix(), 1e-12));
}

TEST(Pose2D, ComposeMovesAlongHeading) {
  const Pose2D p{1.0, 1.0, M_PI / 2};
  const Pose2D q = p.compose(Pose2D{2.0, 0.0, 0.0});  // 2 m forward while facing +y
  EXPECT_NEAR(q.x, 1.0, 1e-12);
  EXPECT_NEAR(q.y, 3.0, 1e-12);
  EXPECT_NEAR(p.distanceTo(q), 2.0, 1e-12);
}

TEST(WrapAngle, StaysInHalfOpenRange) {
  EXPECT_NEAR(wrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(-0.5), -0.5, 1e-12);
  EXPECT_NEAR(wrapAngle(2 * M_PI + 0.25), 0.25, 1e-12);
}

TEST(Pose2D, FinitenessCheck) {
  EXPECT_TRUE((Pose2D{0, 0, 0}).isFinite());
  EXPECT_FALSE((Pose2D{NAN, 0, 0}).isFinite());
  EXPECT_FALSE((Pose2D{0, 0, INFINITY}).isFinite());
}

TEST(Se2, YawFromAUnitQuaternionAndRefusalOfOthers) {
  double yaw = 0.0;
  std::string why;
  ASSERT_TRUE(yawFromQuaternion(std::cos(0.5), 0.0, 0.0, std::sin(0.5), yaw, why));
  EXPECT_NEAR(yaw, 1.0, 1e-12);
  // Slightly off unit: normalised first (the unnormalised formula gives 1.066 at norm 1.04).
  ASSERT_TRUE(yawFromQuaternion(1.04 * std::cos(0.5), 0.0, 0.0, 1.04 * std::sin(0.5), yaw, why));
  EXPECT_NEAR(yaw, 1.0, 1e-12);
  EXPECT_FALSE(yawFromQuaternion(0.0, 0.0, 0.0, 0.0, yaw, why));
  EXPECT_EQ(why, "orientation quaternion has norm 0 (must be 1 +- 0.05)");
  EXPECT_FALSE(yawFromQuaternion(1.1, 0.0, 0.0, 0.0, yaw, why));
  EXPECT_FALSE(yawFromQuaternion(std::nan(""), 0.0, 0.0, 1.0, yaw, why));
}
