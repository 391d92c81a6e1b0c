#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "fixtures.hpp"
#include "sterling/core/bev_projector.hpp"

using namespace sterling::core;
using sterling::test::cameraPose;
using sterling::test::intrinsics;
using sterling::test::spotCamera;

TEST(BevProjector, BrightDotLandsOnItsBevPixel) {
  const GroundPlaneCamera cam = spotCamera();
  const BevSpec spec{128.0, 0.0, 5.0, 2.5};
  const BevProjector proj(cam, spec);
  for (const Eigen::Vector2d& g : {Eigen::Vector2d(2.0, 0.3), Eigen::Vector2d(1.4, -0.8), Eigen::Vector2d(3.0, 0.9)}) {
    const auto px = cam.project(Eigen::Vector3d(g.x(), g.y(), 0.0));
    ASSERT_TRUE(px.has_value());
    cv::Mat img = cv::Mat::zeros(480, 640, CV_8UC1);
    cv::circle(img, cv::Point(cvRound(px->x()), cvRound(px->y())), 2, cv::Scalar(255), cv::FILLED);
    const BevImage bev = proj.warp(img);
    ASSERT_EQ(bev.image.size(), cv::Size(spec.width(), spec.height()));
    // Centroid of the warped dot.
    const cv::Moments m = cv::moments(bev.image, false);
    ASSERT_GT(m.m00, 0.0);
    const double col = m.m10 / m.m00, row = m.m01 / m.m00;
    EXPECT_NEAR(col, (2.5 - g.y()) * 128.0, 2.0);
    EXPECT_NEAR(row, (5.0 - g.x()) * 128.0, 2.0);
  }
}

TEST(BevProjector, ValidityFollowsTheFieldOfView) {
  const GroundPlaneCamera cam = spotCamera();
  const BevSpec spec{100.0, 0.0, 5.0, 2.5};
  const BevProjector proj(cam, spec);
  const cv::Mat& valid = proj.validMask();
  auto at = [&](double x, double y) {
    const Eigen::Vector3d b = spec.groundToBev() * Eigen::Vector3d(x, y, 1.0);
    return valid.at<uint8_t>(static_cast<int>(b.y()), static_cast<int>(b.x()));
  };
  EXPECT_EQ(at(0.05, 0.0), 0);    // under the robot: not visible
  EXPECT_EQ(at(3.0, 0.0), 255);   // ahead: visible
  EXPECT_EQ(at(1.2, 2.4), 0);     // far to the side at close range: outside the field of view
  EXPECT_GT(proj.visibleFraction(), 0.2);
  EXPECT_LT(proj.visibleFraction(), 0.9);
  // Every valid pixel's ground point projects inside the image; every invalid one does not.
  int checked = 0;
  for (int r = 0; r < valid.rows; r += 7)
    for (int c = 0; c < valid.cols; c += 7) {
      const Eigen::Vector3d g = spec.bevToGround() * Eigen::Vector3d(c, r, 1.0);
      const auto px = cam.project(Eigen::Vector3d(g.x(), g.y(), 0.0));
      const bool inside = px && cam.inImage(px->x(), px->y());
      EXPECT_EQ(valid.at<uint8_t>(r, c) == 255, inside) << "at BEV pixel " << c << "," << r;
      ++checked;
    }
  EXPECT_GT(checked, 1000);
}

TEST(BevProjector, InvalidPixelsAreZeroAndTypesArePreserved) {
  const BevProjector proj(spotCamera(), BevSpec{64.0, 0.0, 5.0, 2.5});
  const cv::Mat img3(480, 640, CV_8UC3, cv::Scalar(10, 20, 30));
  const BevImage b3 = proj.warp(img3);
  EXPECT_EQ(b3.image.type(), CV_8UC3);
  cv::Mat invalid_pixels;
  b3.image.copyTo(invalid_pixels, b3.valid == 0);
  EXPECT_EQ(cv::countNonZero(invalid_pixels.reshape(1)), 0);
  const cv::Scalar mean_valid = cv::mean(b3.image, b3.valid);
  EXPECT_NEAR(mean_valid[0], 10.0, 1e-9);
  EXPECT_NEAR(mean_valid[2], 30.0, 1e-9);
  const BevImage b16 = proj.warp(cv::Mat(480, 640, CV_16UC1, cv::Scalar(4000)));
  EXPECT_EQ(b16.image.type(), CV_16UC1);
  const BevImage bf = proj.warp(cv::Mat(480, 640, CV_32FC4, cv::Scalar::all(0.5)));
  EXPECT_EQ(bf.image.type(), CV_32FC4);
}

TEST(BevProjector, RejectsBadImagesAndCameras) {
  const BevProjector proj(spotCamera(), BevSpec{});
  EXPECT_THROW(proj.warp(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(proj.warp(cv::Mat(240, 320, CV_8UC3)), std::invalid_argument);
  EXPECT_THROW(proj.warp(cv::Mat(480, 640, CV_64FC1)), std::invalid_argument);
  EXPECT_THROW(proj.warp(cv::Mat(480, 640, CV_8UC2)), std::invalid_argument);
  const Eigen::Matrix3d k = intrinsics(200, 200, 320, 240);
  // No image size.
  EXPECT_THROW(BevProjector(GroundPlaneCamera(k, cameraPose(0, 0, 1, 0.3)), BevSpec{}), std::invalid_argument);
  // Level camera with a narrow field of view sees none of a BEV region that ends at 3 m.
  const GroundPlaneCamera level(intrinsics(2000, 2000, 320, 240), cameraPose(0, 0, 1.0, 0.0), 640, 480);
  EXPECT_THROW(BevProjector(level, BevSpec{100.0, 0.0, 3.0, 1.0}), std::invalid_argument);
  // Looking at the sky.
  const GroundPlaneCamera up(k, cameraPose(0, 0, 1.0, -1.2), 640, 480);
  EXPECT_THROW(BevProjector(up, BevSpec{}), std::invalid_argument);
}

TEST(BevProjector, CamerasBeyondOpenCVsRemapLimitAreRefused) {
  // Found by fuzzing: a 40000 px wide camera was accepted (its remap tables saturated at 32767 px) and
  // warp() then threw cv::Exception instead of std::invalid_argument.
  const BevSpec spec{20.0, 0.5, 5.0, 2.5};
  const Eigen::Matrix4d pose = cameraPose(0.0, 0.0, 0.7, 0.3);
  EXPECT_THROW(BevProjector(GroundPlaneCamera(intrinsics(300, 300, 20000, 2), pose, 40000, 4), spec),
               std::invalid_argument);
  EXPECT_THROW(BevProjector(GroundPlaneCamera(intrinsics(300, 300, 2, 20000), pose, 4, 32767), spec),
               std::invalid_argument);
  EXPECT_NO_THROW(BevProjector(GroundPlaneCamera(intrinsics(300, 300, 16000, 200), pose, 32766, 400), spec));
}
