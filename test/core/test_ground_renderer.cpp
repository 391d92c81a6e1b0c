#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "fixtures.hpp"
#include "sterling/core/bev_projector.hpp"
#include "sterling/core/ground_renderer.hpp"

using namespace sterling::core;
using sterling::test::sampleTexture;
using sterling::test::smoothTexture;
using sterling::test::spotCamera;

TEST(GroundRenderer, MarkerAppearsAtItsProjectedPixel) {
  const GroundPlaneCamera cam = spotCamera();
  GroundTexture tex{cv::Mat(800, 800, CV_8UC3, cv::Scalar(40, 40, 40)), 100.0, -2.0, 6.0};  // 8 m x 8 m
  const Pose2D robot{1.0, 2.0, 0.6};
  // A 10 cm white square at 2.5 m ahead, 0.4 m left of the robot.
  const Pose2D marker = robot.compose(Pose2D{2.5, 0.4, 0.0});
  const cv::Point centre(cvRound((marker.x - tex.x_min) * 100.0), cvRound((tex.y_max - marker.y) * 100.0));
  cv::rectangle(tex.image, centre - cv::Point(5, 5), centre + cv::Point(5, 5), cv::Scalar(255, 255, 255), cv::FILLED);

  const cv::Mat img = GroundRenderer().render(cam, tex, robot);
  ASSERT_EQ(img.size(), cv::Size(640, 480));
  ASSERT_EQ(img.type(), CV_8UC3);
  cv::Mat gray, bright;
  cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
  const cv::Mat ground = GroundRenderer().groundMask(cam);
  cv::threshold(gray, bright, 150, 255, cv::THRESH_BINARY);
  bright &= ground;  // the sky is bright too
  const cv::Moments m = cv::moments(bright, true);
  ASSERT_GT(m.m00, 4.0);
  const auto expected = cam.project(Eigen::Vector3d(2.5, 0.4, 0.0));
  ASSERT_TRUE(expected.has_value());
  EXPECT_NEAR(m.m10 / m.m00, expected->x(), 1.0);
  EXPECT_NEAR(m.m01 / m.m00, expected->y(), 1.0);
}

TEST(GroundRenderer, SkyAboveTheHorizonGroundBelow) {
  const double pitch = 10.0 * M_PI / 180.0;
  const GroundPlaneCamera cam = spotCamera(10.0);
  RenderOptions opt;
  opt.max_range = 0.0;  // true horizon
  const GroundRenderer renderer(opt);
  const cv::Mat mask = renderer.groundMask(cam);
  const double horizon = cam.K()(1, 2) - cam.K()(1, 1) * std::tan(pitch);
  for (int v = 0; v < 480; v += 5) {
    const int ground = cv::countNonZero(mask.row(v));
    if (v < horizon - 1.0) EXPECT_EQ(ground, 0) << "row " << v;
    if (v > horizon + 1.0) EXPECT_EQ(ground, 640) << "row " << v;
  }
  const GroundTexture tex = smoothTexture(-10, 10, 20, 20, 20);
  const cv::Mat img = renderer.render(cam, tex, Pose2D{});
  const cv::Vec3b top = img.at<cv::Vec3b>(0, 320);
  // Top row is sky: between horizon and zenith colours.
  for (int c = 0; c < 3; ++c) {
    EXPECT_GE(top[c], std::min(opt.sky_zenith[c], opt.sky_horizon[c]));
    EXPECT_LE(top[c], std::max(opt.sky_zenith[c], opt.sky_horizon[c]));
  }
  // A max range turns distant ground into sky.
  RenderOptions near = opt;
  near.max_range = 5.0;
  EXPECT_LT(cv::countNonZero(GroundRenderer(near).groundMask(cam)), cv::countNonZero(mask));
}

TEST(GroundRenderer, RenderThenBevWarpReproducesTheTexture) {
  const GroundPlaneCamera cam = spotCamera();
  const BevSpec spec{64.0, 0.0, 4.0, 2.0};
  const BevProjector proj(cam, spec);
  const GroundTexture tex = smoothTexture(-5, 15, 20, 20, 100);
  const Pose2D robot{3.0, 4.0, -0.4};
  const cv::Mat img = GroundRenderer().render(cam, tex, robot);
  const BevImage bev = proj.warp(img);

  double err = 0.0;
  int n = 0;
  for (int r = 0; r < bev.image.rows; ++r)
    for (int c = 0; c < bev.image.cols; ++c) {
      if (!bev.valid.at<uint8_t>(r, c)) continue;
      const Eigen::Vector3d g = spec.bevToGround() * Eigen::Vector3d(c, r, 1.0);
      const Pose2D w = robot.compose(Pose2D{g.x(), g.y(), 0.0});
      const cv::Vec3f want = sampleTexture(tex, w.x, w.y);
      const cv::Vec3b got = bev.image.at<cv::Vec3b>(r, c);
      for (int k = 0; k < 3; ++k) err += std::abs(want[k] - got[k]);
      n += 3;
    }
  ASSERT_GT(n, 3 * 20000);
  EXPECT_LT(err / n, 3.0) << "mean absolute error per channel (0-255)";
}

TEST(GroundRenderer, OutsideTheTextureIsTheOutsideColour) {
  const GroundPlaneCamera cam = spotCamera();
  const GroundTexture tex{cv::Mat(100, 100, CV_8UC3, cv::Scalar(0, 255, 0)), 100.0, 50.0, 50.0};  // far away
  RenderOptions opt;
  opt.outside = cv::Vec3b(1, 2, 3);
  const cv::Mat img = GroundRenderer(opt).render(cam, tex, Pose2D{});
  EXPECT_EQ(img.at<cv::Vec3b>(470, 320), cv::Vec3b(1, 2, 3));
}

TEST(GroundRenderer, RejectsBadTextures) {
  const GroundPlaneCamera cam = spotCamera();
  const GroundRenderer r;
  EXPECT_THROW(r.render(cam, GroundTexture{cv::Mat(), 10, 0, 0}, Pose2D{}), std::invalid_argument);
  EXPECT_THROW(r.render(cam, GroundTexture{cv::Mat(10, 10, CV_8UC1), 10, 0, 0}, Pose2D{}), std::invalid_argument);
  EXPECT_THROW(r.render(cam, GroundTexture{cv::Mat(10, 10, CV_8UC3), 0, 0, 0}, Pose2D{}), std::invalid_argument);
  EXPECT_THROW(r.render(cam, GroundTexture{cv::Mat(10, 10, CV_8UC3), 10, NAN, 0}, Pose2D{}), std::invalid_argument);
  EXPECT_THROW(r.render(cam, GroundTexture{cv::Mat(10, 10, CV_8UC3), 10, 0, 0}, Pose2D{NAN, 0, 0}),
               std::invalid_argument);
  EXPECT_THROW(GroundRenderer(RenderOptions{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, -1.0}), std::invalid_argument);
}
