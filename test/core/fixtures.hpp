// Shared test fixtures: Spot-like cameras and smooth procedural ground textures.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>
#include <cmath>

#include "sterling/core/camera_model.hpp"
#include "sterling/core/costmap_tiler.hpp"
#include "sterling/core/ground_renderer.hpp"

namespace sterling {
namespace test {

/// Optical-frame axes in base_link for a forward camera pitched down by `pitch` (rad) and turned
/// left by `yaw` (rad), placed at (x, y, z).
inline Eigen::Matrix4d cameraPose(double x, double y, double z, double pitch, double yaw = 0.0) {
  Eigen::Matrix3d level;  // columns: optical x (right), y (down), z (forward) in base_link
  level.col(0) = Eigen::Vector3d(0, -1, 0);
  level.col(1) = Eigen::Vector3d(0, 0, -1);
  level.col(2) = Eigen::Vector3d(1, 0, 0);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix() *
                            level;
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t.topLeftCorner<3, 3>() = r;
  t.topRightCorner<3, 1>() = Eigen::Vector3d(x, y, z);
  return t;
}

inline Eigen::Matrix3d intrinsics(double fx, double fy, double cx, double cy) {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

/// The Spot's front camera scaled to 640x480 (reference.md: fx 984.8 at 2048 px), 0.73 m high,
/// 15 deg down, 0.35 m ahead of base_link.
inline core::GroundPlaneCamera spotCamera(double pitch_deg = 15.0) {
  const double s = 640.0 / 2048.0;
  return core::GroundPlaneCamera(intrinsics(984.8 * s, 984.7 * s, 1020.6 * s, 780.6 * s),
                                 cameraPose(0.35, 0.0, 0.73, pitch_deg * M_PI / 180.0), 640, 480);
}

/// A smooth colour texture (sum of low-frequency sinusoids plus a blurred checker), sized
/// `w_m` x `h_m` metres at `res` px/m with world x in [x_min, x_min + w_m], y in [y_max - h_m, y_max].
inline core::GroundTexture smoothTexture(double x_min, double y_max, double w_m, double h_m, double res) {
  cv::Mat img(static_cast<int>(h_m * res), static_cast<int>(w_m * res), CV_8UC3);
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const double x = x_min + c / res, y = y_max - r / res;
      const double a = std::sin(1.3 * x) * std::cos(0.9 * y), b = std::sin(0.7 * x + 1.1 * y);
      const int checker = (static_cast<int>(std::floor(x / 0.8)) + static_cast<int>(std::floor(y / 0.8))) & 1;
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<uint8_t>(128 + 60 * a + 40 * checker),
                                          cv::saturate_cast<uint8_t>(128 + 70 * b - 30 * checker),
                                          cv::saturate_cast<uint8_t>(100 + 50 * a * b + 60 * checker));
    }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.05 * res);  // keep edges soft: no aliasing in tests
  return core::GroundTexture{img, res, x_min, y_max};
}

/// Bilinear sample of the texture at world (x, y).
inline cv::Vec3f sampleTexture(const core::GroundTexture& t, double x, double y) {
  cv::Mat patch;
  const cv::Point2f p(static_cast<float>((x - t.x_min) * t.resolution),
                      static_cast<float>((t.y_max - y) * t.resolution));
  cv::getRectSubPix(t.image, cv::Size(1, 1), p, patch, CV_32F);
  return patch.at<cv::Vec3f>(0, 0);
}

/// A costmap with every cell costed by `cost(k)` (k = row * cols + col), as a full batch would give it.
template <typename CostOf>
core::TerrainCostmap everyCell(const core::CostmapTiler& tiler, CostOf cost) {
  core::TileBatch all;
  std::vector<float> costs;
  for (int k = 0; k < tiler.rows() * tiler.cols(); ++k) {
    all.cells.push_back(k);
    costs.push_back(cost(k));
  }
  return tiler.assemble(all, costs);
}

}  // namespace test
}  // namespace sterling
