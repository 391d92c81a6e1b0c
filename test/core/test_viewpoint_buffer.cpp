#include <gtest/gtest.h>

#include "fixtures.hpp"
#include "sterling/core/bev_projector.hpp"
#include "sterling/core/ground_renderer.hpp"
#include "sterling/core/viewpoint_buffer.hpp"

using namespace sterling::core;
using sterling::test::sampleTexture;
using sterling::test::smoothTexture;
using sterling::test::spotCamera;

namespace {

const BevSpec kSpec{128.0, 0.0, 4.0, 2.0};

cv::Mat blankBev() { return cv::Mat(kSpec.height(), kSpec.width(), CV_8UC3, cv::Scalar::all(0)); }
cv::Mat fullMask() { return cv::Mat(kSpec.height(), kSpec.width(), CV_8UC1, cv::Scalar(255)); }

// Mean absolute difference (0-255 per channel) between a patch and the texture under `query`.
double patchError(const Patch& p, const PatchSpec& spec, const GroundTexture& tex, const Pose2D& query) {
  const Eigen::Matrix3d to_local = spec.patchToLocal();
  double err = 0.0;
  int n = 0;
  for (int r = 0; r < spec.side_px; ++r)
    for (int c = 0; c < spec.side_px; ++c) {
      const cv::Vec3b got = p.image.at<cv::Vec3b>(r, c);
      if (got == cv::Vec3b(0, 0, 0)) continue;  // invalid pixel
      const Eigen::Vector3d l = to_local * Eigen::Vector3d(c, r, 1.0);
      const Pose2D w = query.compose(Pose2D{l.x(), l.y(), 0.0});
      const cv::Vec3f want = sampleTexture(tex, w.x, w.y);
      for (int k = 0; k < 3; ++k) err += std::abs(want[k] - got[k]);
      n += 3;
    }
  return n ? err / n : 1e9;
}

}  // namespace

TEST(PatchSpec, PatchCoversExactlyTheSquareUnderThePose) {
  const PatchSpec spec;  // 64 px, 0.5 m
  const Eigen::Matrix3d m = spec.patchToLocal();
  // Pixel centres sit half a pixel in from the square's edges.
  const Eigen::Vector3d top_left = m * Eigen::Vector3d(0, 0, 1);
  const Eigen::Vector3d bottom_right = m * Eigen::Vector3d(63, 63, 1);
  const double half_px = 0.5 * 0.5 / 64.0;
  EXPECT_NEAR(top_left.x(), 0.25 - half_px, 1e-12);   // forward is up
  EXPECT_NEAR(top_left.y(), 0.25 - half_px, 1e-12);   // left is left
  EXPECT_NEAR(bottom_right.x(), -0.25 + half_px, 1e-12);
  EXPECT_NEAR(bottom_right.y(), -0.25 + half_px, 1e-12);
}

TEST(ViewpointBuffer, KeepsFramesByTravelCountAndDistance) {
  ViewpointBuffer buf(kSpec, ViewpointBufferParams{0.1, 5, 2.0});
  EXPECT_EQ(buf.add(0.0, Pose2D{0, 0, 0}, blankBev(), fullMask()), ViewpointBuffer::AddResult::kAdded);
  EXPECT_EQ(buf.add(0.1, Pose2D{0.05, 0, 0}, blankBev(), fullMask()), ViewpointBuffer::AddResult::kTooClose);
  EXPECT_EQ(buf.size(), 1u);
  for (int i = 1; i <= 7; ++i)
    EXPECT_EQ(buf.add(0.1 * i, Pose2D{0.1 * i, 0, 0}, blankBev(), fullMask()), ViewpointBuffer::AddResult::kAdded);
  EXPECT_EQ(buf.size(), 5u);  // max_frames
  EXPECT_NEAR(buf.frames().front().pose.x, 0.3, 1e-12);
  // A 2.5 m jump: every older frame is now beyond max_distance.
  EXPECT_EQ(buf.add(1.0, Pose2D{3.2, 0, 0}, blankBev(), fullMask()), ViewpointBuffer::AddResult::kAdded);
  EXPECT_EQ(buf.size(), 1u);
  // Time going backwards (bag restarted) clears the buffer.
  EXPECT_EQ(buf.add(0.5, Pose2D{9, 9, 0}, blankBev(), fullMask()), ViewpointBuffer::AddResult::kResetTimeJump);
  EXPECT_EQ(buf.size(), 1u);
  EXPECT_NEAR(buf.frames().back().pose.x, 9.0, 1e-12);
}

TEST(ViewpointBuffer, RejectsMismatchedFrames) {
  ViewpointBuffer buf(kSpec);
  EXPECT_THROW(buf.add(0, Pose2D{}, cv::Mat(10, 10, CV_8UC3), cv::Mat(10, 10, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(buf.add(0, Pose2D{}, blankBev(), cv::Mat(kSpec.height(), kSpec.width(), CV_8UC3)),
               std::invalid_argument);
  EXPECT_THROW(buf.add(NAN, Pose2D{}, blankBev(), fullMask()), std::invalid_argument);
  EXPECT_THROW(buf.add(0, Pose2D{0, NAN, 0}, blankBev(), fullMask()), std::invalid_argument);
  EXPECT_THROW(buf.patchesAt(Pose2D{INFINITY, 0, 0}), std::invalid_argument);
  EXPECT_THROW(ViewpointBuffer(kSpec, ViewpointBufferParams{-1.0, 20, 2.0}), std::invalid_argument);
  EXPECT_THROW(ViewpointBuffer(kSpec, ViewpointBufferParams{0.1, 0, 2.0}), std::invalid_argument);
  EXPECT_THROW(ViewpointBuffer(kSpec, ViewpointBufferParams{}, PatchSpec{64, 0.5, 1.5}), std::invalid_argument);
  EXPECT_THROW(ViewpointBuffer(kSpec, ViewpointBufferParams{}, PatchSpec{1, 0.5, 0.5}), std::invalid_argument);
  EXPECT_EQ(buf.size(), 0u);
  // One sample's patches come from every kept frame: a grey frame after an RGB one is refused.
  ASSERT_EQ(buf.add(0, Pose2D{}, blankBev(), fullMask()), ViewpointBuffer::AddResult::kAdded);
  EXPECT_THROW(buf.add(1, Pose2D{0.5, 0, 0}, cv::Mat(kSpec.height(), kSpec.width(), CV_8UC1, cv::Scalar(0)), fullMask()),
               std::invalid_argument);
  EXPECT_EQ(buf.size(), 1u);
}

TEST(ViewpointBuffer, PatchesFromRenderedFramesMatchTheTextureUnderTheRobot) {
  const GroundPlaneCamera cam = spotCamera();
  const BevProjector proj(cam, kSpec);
  const GroundTexture tex = smoothTexture(-5, 10, 20, 20, 128);
  const GroundRenderer renderer;
  ViewpointBuffer buf(kSpec);  // paper defaults: 0.1 m, 20 frames, 2 m; 64 px = 0.5 m

  // Drive along a gentle curve; frames every 6 cm, so every other one is kept (12 cm apart) and
  // the 2 m limit leaves 17 of them.
  Pose2D pose{0.0, 0.0, 0.3};
  std::vector<Pose2D> path;
  for (int i = 0; i < 60; ++i) {
    path.push_back(pose);
    const BevImage bev = proj.warp(renderer.render(cam, tex, pose));
    buf.add(0.05 * i, pose, bev.image.clone(), bev.valid);
    pose = pose.compose(Pose2D{0.06, 0.0, 0.01});
  }
  EXPECT_EQ(buf.size(), 17u);
  // Query where the robot is now: the ground under it was seen from earlier viewpoints only.
  const Pose2D query = path.back();
  const std::vector<Patch> patches = buf.patchesAt(query);
  ASSERT_GE(patches.size(), 5u);
  ASSERT_LE(patches.size(), 20u);
  const PatchSpec spec;
  double prev_stamp = 1e9;
  for (const Patch& p : patches) {
    EXPECT_EQ(p.image.size(), cv::Size(64, 64));
    EXPECT_GE(p.valid_fraction, 0.5);
    EXPECT_LE(p.distance, 2.0);
    EXPECT_LT(p.source_stamp, prev_stamp);  // newest first
    prev_stamp = p.source_stamp;
    EXPECT_LT(patchError(p, spec, tex, query), 4.0) << "patch from the frame at t=" << p.source_stamp;
  }
  // The frame taken at the query pose itself cannot see under the robot.
  const Patch own = buf.cut(buf.frames().back(), query);
  EXPECT_LT(own.valid_fraction, 0.01);
}

TEST(ViewpointBuffer, PatchOrientationFollowsTheQueryHeading) {
  // A BEV whose left half (y > 0) is bright: for a query turned 90 deg left at the same spot, the
  // square's "forward" points to +y, so the patch's top half (forward) must be bright.
  ViewpointBuffer buf(kSpec);
  cv::Mat bev = blankBev();
  bev(cv::Rect(0, 0, kSpec.width() / 2, kSpec.height())).setTo(cv::Scalar::all(200));
  buf.add(0.0, Pose2D{0, 0, 0}, bev, fullMask());
  const Patch p = buf.cut(buf.frames().front(), Pose2D{1.0, 0.0, M_PI / 2});
  EXPECT_NEAR(p.valid_fraction, 1.0, 1e-12);
  const double top = cv::mean(p.image(cv::Rect(0, 0, 64, 30)))[0];
  const double bottom = cv::mean(p.image(cv::Rect(0, 34, 64, 30)))[0];
  EXPECT_NEAR(top, 200.0, 1.0);
  EXPECT_NEAR(bottom, 0.0, 1.0);
}

TEST(ViewpointBuffer, LowValidityPatchesAreRejected) {
  ViewpointBuffer buf(kSpec, ViewpointBufferParams{}, PatchSpec{64, 0.5, 0.5});
  cv::Mat mask = fullMask();
  // Only the right 40 % of the square under (1, 0) is seen.
  const Eigen::Vector3d edge = kSpec.groundToBev() * Eigen::Vector3d(1.0, -0.05, 1.0);
  mask(cv::Rect(0, 0, static_cast<int>(edge.x()), kSpec.height())).setTo(0);
  buf.add(0.0, Pose2D{}, blankBev(), mask);
  const Patch p = buf.cut(buf.frames().front(), Pose2D{1.0, 0.0, 0.0});
  EXPECT_NEAR(p.valid_fraction, 0.4, 0.03);
  EXPECT_TRUE(buf.patchesAt(Pose2D{1.0, 0.0, 0.0}).empty());
  EXPECT_EQ(buf.patchesAt(Pose2D{1.0, -0.5, 0.0}).size(), 1u);  // fully inside the seen part
  EXPECT_TRUE(buf.patchesAt(Pose2D{2.5, 0.0, 0.0}).empty());    // beyond max_distance
}
