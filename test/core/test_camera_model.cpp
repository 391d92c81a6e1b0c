#include <gtest/gtest.h>

#include <cmath>

#include "fixtures.hpp"
#include "sterling/core/camera_model.hpp"

using namespace sterling::core;
using sterling::test::cameraPose;
using sterling::test::intrinsics;

namespace {
const Eigen::Matrix3d kK = intrinsics(500.0, 480.0, 320.0, 240.0);
}

TEST(GroundPlaneCamera, DownwardCameraProjectsAnalytically) {
  // Looking straight down from 1.2 m above (0.5, 0.2): image x = -left, image y = -forward.
  const double h = 1.2;
  const GroundPlaneCamera cam(kK, cameraPose(0.5, 0.2, h, M_PI / 2), 640, 480);
  for (double a : {-0.4, 0.0, 0.3})
    for (double b : {-0.5, 0.1, 0.6}) {
      const auto px = cam.project(Eigen::Vector3d(0.5 + a, 0.2 + b, 0.0));
      ASSERT_TRUE(px.has_value());
      EXPECT_NEAR(px->x(), 320.0 - 500.0 * b / h, 1e-9);
      EXPECT_NEAR(px->y(), 240.0 - 480.0 * a / h, 1e-9);
      // Homography and explicit projection agree.
      const Eigen::Vector3d uvw = cam.groundToPixel() * Eigen::Vector3d(0.5 + a, 0.2 + b, 1.0);
      EXPECT_NEAR(uvw.x() / uvw.z(), px->x(), 1e-9);
      EXPECT_NEAR(uvw.y() / uvw.z(), px->y(), 1e-9);
      EXPECT_NEAR(uvw.z(), h, 1e-9);  // w is the depth along the optical axis
    }
}

TEST(GroundPlaneCamera, PitchedCameraSeesPointAheadBelowCentre) {
  const double h = 0.73, pitch = 15.0 * M_PI / 180.0;
  const GroundPlaneCamera cam(kK, cameraPose(0.0, 0.0, h, pitch), 640, 480);
  for (double d : {1.0, 2.0, 4.0}) {
    const auto px = cam.project(Eigen::Vector3d(d, 0.0, 0.0));
    ASSERT_TRUE(px.has_value());
    EXPECT_NEAR(px->x(), 320.0, 1e-9);
    EXPECT_NEAR(px->y(), 240.0 + 480.0 * std::tan(std::atan(h / d) - pitch), 1e-9);
  }
  // The horizon is fy * tan(pitch) above the centre: rays above it miss the ground.
  const double horizon = 240.0 - 480.0 * std::tan(pitch);
  EXPECT_FALSE(cam.groundPointOfPixel(320.0, horizon - 1.0).has_value());
  EXPECT_TRUE(cam.groundPointOfPixel(320.0, horizon + 1.0).has_value());
}

TEST(GroundPlaneCamera, GroundPointOfPixelInvertsProjection) {
  const GroundPlaneCamera cam(kK, cameraPose(0.3, -0.1, 0.9, 0.4, 0.2), 640, 480);
  for (double x : {1.0, 2.5, 4.0})
    for (double y : {-1.0, 0.0, 0.8}) {
      const auto px = cam.project(Eigen::Vector3d(x, y, 0.0));
      ASSERT_TRUE(px.has_value());
      const auto g = cam.groundPointOfPixel(px->x(), px->y());
      ASSERT_TRUE(g.has_value());
      EXPECT_NEAR(g->x(), x, 1e-9);
      EXPECT_NEAR(g->y(), y, 1e-9);
    }
  // Points behind the camera do not project.
  EXPECT_FALSE(cam.project(Eigen::Vector3d(-2.0, 0.0, 0.0)).has_value());
}

TEST(BevHomography, MapsProjectedPointsToBevConvention) {
  const GroundPlaneCamera cam(kK, cameraPose(0.35, 0.0, 0.73, 0.26), 640, 480);
  const BevSpec spec{150.0, 0.0, 5.0, 2.5};
  const Eigen::Matrix3d h = bevHomography(cam, spec);
  for (double x : {1.0, 2.0, 3.5})
    for (double y : {-0.7, 0.0, 1.1}) {
      const auto px = cam.project(Eigen::Vector3d(x, y, 0.0));
      ASSERT_TRUE(px.has_value());
      const Eigen::Vector3d b = h * Eigen::Vector3d(px->x(), px->y(), 1.0);
      EXPECT_NEAR(b.x() / b.z(), (2.5 - y) * 150.0, 1e-6);
      EXPECT_NEAR(b.y() / b.z(), (5.0 - x) * 150.0, 1e-6);
    }
  EXPECT_NEAR(h(2, 2), 1.0, 1e-12);
}

TEST(BevSpec, SizeAndMatricesAreInverse) {
  const BevSpec spec{128.0, 0.5, 4.5, 2.0};
  EXPECT_EQ(spec.width(), 512);
  EXPECT_EQ(spec.height(), 512);
  EXPECT_TRUE((spec.groundToBev() * spec.bevToGround()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  const Eigen::Vector3d robot_front = spec.groundToBev() * Eigen::Vector3d(0.5, 0.0, 1.0);
  EXPECT_NEAR(robot_front.x(), 256.0, 1e-12);  // bottom centre
  EXPECT_NEAR(robot_front.y(), 512.0, 1e-12);
}

TEST(BevSpec, RejectsBadValues) {
  EXPECT_THROW((BevSpec{0.0, 0.0, 5.0, 2.5}).validate(), std::invalid_argument);
  EXPECT_THROW((BevSpec{NAN, 0.0, 5.0, 2.5}).validate(), std::invalid_argument);
  EXPECT_THROW((BevSpec{100.0, 3.0, 2.0, 2.5}).validate(), std::invalid_argument);
  EXPECT_THROW((BevSpec{100.0, 0.0, 5.0, -1.0}).validate(), std::invalid_argument);
  EXPECT_THROW((BevSpec{1e5, 0.0, 5.0, 2.5}).validate(), std::invalid_argument);  // 500k px
}

TEST(GroundPlaneCamera, RejectsBadInput) {
  const Eigen::Matrix4d pose = cameraPose(0, 0, 1.0, 0.3);
  Eigen::Matrix3d k = kK;
  k(0, 2) = NAN;
  EXPECT_THROW(GroundPlaneCamera(k, pose), std::invalid_argument);
  k = kK;
  k(0, 0) = -1.0;
  EXPECT_THROW(GroundPlaneCamera(k, pose), std::invalid_argument);
  k = kK;
  k(2, 0) = 0.1;
  EXPECT_THROW(GroundPlaneCamera(k, pose), std::invalid_argument);
  EXPECT_THROW(GroundPlaneCamera(kK, cameraPose(0, 0, -0.2, 0.3)), std::invalid_argument);  // below ground
  Eigen::Matrix4d scaled = pose;
  scaled.topLeftCorner<3, 3>() *= 2.0;
  EXPECT_THROW(GroundPlaneCamera(kK, scaled), std::invalid_argument);
  Eigen::Matrix4d mirrored = pose;
  mirrored.col(0) *= -1.0;
  EXPECT_THROW(GroundPlaneCamera(kK, mirrored), std::invalid_argument);
  Eigen::Matrix4d nan_pose = pose;
  nan_pose(1, 3) = INFINITY;
  EXPECT_THROW(GroundPlaneCamera(kK, nan_pose), std::invalid_argument);
  EXPECT_THROW(GroundPlaneCamera(kK, pose, 640, 0), std::invalid_argument);
  EXPECT_THROW(GroundPlaneCamera(kK, pose, -1, -1), std::invalid_argument);
}

TEST(BevHomography, CameraLookingAtTheSkyIsAnError) {
  const GroundPlaneCamera up(kK, cameraPose(0, 0, 1.0, -M_PI / 2));  // optical axis straight up
  EXPECT_THROW(bevHomography(up, BevSpec{}), std::invalid_argument);
  const GroundPlaneCamera backwards(kK, cameraPose(0, 0, 1.0, 0.3, M_PI));  // looks behind the robot
  EXPECT_THROW(bevHomography(backwards, BevSpec{100.0, 0.5, 5.0, 1.0}), std::invalid_argument);
}

TEST(BevSpec, SizesThatWrapAroundAnIntAreRefused) {
  // Found by fuzzing: 2 * half_width * resolution = 2^32 + 480 px rounded to int gave a "valid" 480 px.
  const BevSpec wraps{1.0, 0.0, 2.0, 2147483888.0};
  EXPECT_THROW(wraps.validate(), std::invalid_argument);
  EXPECT_THROW((BevSpec{1e10, 0.0, 2e-9, 2.5}).validate(), std::invalid_argument);  // 5e10 x 20 px
  EXPECT_NO_THROW((BevSpec{1.0, 0.0, 2.0, 8192.0}).validate());                     // 16384 x 2 px: the limit
  EXPECT_NO_THROW((BevSpec{128.0, 0.0, 32.0, 16.0}).validate());                   // 4096 x 4096 px: the area limit
  EXPECT_THROW((BevSpec{1000.0, 0.0, 16.38, 8.19}).validate(), std::invalid_argument);  // 16380 x 16380 px
  EXPECT_THROW((BevSpec{128.0, 0.0, 32.1, 16.0}).validate(), std::invalid_argument);
}

TEST(CameraInfoIntrinsics, PForARectifiedImageKForARawOneAndDistortionFlagged) {
  const double K[9] = {500, 0, 320, 0, 505, 240, 0, 0, 1};
  const double P0[12] = {0};
  const double P[12] = {480, 0, 318, 0, 0, 482, 241, 0, 0, 0, 1, 0};
  const double D0[5] = {0, 0, 0, 0, 0};
  const double D[5] = {-0.3, 0.1, 0, 0, 0};
  CameraInfoIntrinsics in = intrinsicsFromCameraInfo(K, P0, D0, 5, true);  // P empty (some drivers): K
  EXPECT_FALSE(in.from_P);
  EXPECT_FALSE(in.distorted);
  EXPECT_EQ(in.K(0, 0), 500.0);
  EXPECT_EQ(in.K(1, 2), 240.0);
  in = intrinsicsFromCameraInfo(K, P, D, 5, true);  // image_rect: the rectified image's camera
  EXPECT_TRUE(in.from_P);
  EXPECT_TRUE(in.distorted);
  EXPECT_EQ(in.K(0, 0), 480.0);
  EXPECT_EQ(in.K(1, 1), 482.0);
  EXPECT_EQ(in.K(0, 2), 318.0);
  EXPECT_EQ(in.K(1, 2), 241.0);
  EXPECT_EQ(in.K(2, 2), 1.0);
  EXPECT_EQ(in.K(0, 1), 0.0);
  in = intrinsicsFromCameraInfo(K, P, D, 5, false);  // image_raw: the raw lens' K, whatever P says
  EXPECT_FALSE(in.from_P);
  EXPECT_EQ(in.K(0, 0), 500.0);
  EXPECT_EQ(in.K(0, 2), 320.0);
  EXPECT_TRUE(in.distorted);
  EXPECT_FALSE(intrinsicsFromCameraInfo(K, P, nullptr, 0, false).distorted);  // no D at all (an empty array)
}

TEST(CameraInfoIntrinsics, RectifiedTopicsAreTheOnesNamedSo) {
  EXPECT_TRUE(isRectifiedTopic("/camera/image_rect"));
  EXPECT_TRUE(isRectifiedTopic("/camera/color/image_rect_color"));
  EXPECT_FALSE(isRectifiedTopic("/camera/image_raw"));
  EXPECT_FALSE(isRectifiedTopic("/spot/camera/frontleft/image"));
}
