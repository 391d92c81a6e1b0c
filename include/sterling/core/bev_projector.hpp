// Warps camera images into the bird's-eye view (BEV) through the ground-plane homography.
#pragma once

#include <opencv2/core.hpp>

#include "sterling/core/camera_model.hpp"

namespace sterling {
namespace core {

/// A BEV image and the pixels of it that the camera saw.
struct BevImage {
  cv::Mat image;  ///< spec.height() x spec.width(), same type as the camera image; 0 where invalid
  cv::Mat valid;  ///< CV_8UC1, 255 where the camera saw the ground, 0 elsewhere
};

/// Precomputes, for one camera (intrinsics, extrinsics, image size) and one BEV spec, where every
/// BEV pixel comes from, so that each frame costs one cv::remap. A BEV pixel is valid when its
/// ground point lies in front of the camera and projects inside the image (bilinear taps included).
class BevProjector {
 public:
  /// @throws std::invalid_argument when the camera has no image size, the spec is invalid, or
  ///         no BEV pixel is visible (camera looking at the sky or away from the region).
  BevProjector(const GroundPlaneCamera& camera, const BevSpec& spec);

  /// Warps one camera image (camera.width() x camera.height(), 8U/16U/32F with 1, 3 or 4
  /// channels). @throws std::invalid_argument naming the size or type that does not fit.
  BevImage warp(const cv::Mat& image) const;

  const BevSpec& spec() const { return spec_; }
  const GroundPlaneCamera& camera() const { return camera_; }
  /// Camera pixel -> BEV pixel homography.
  const Eigen::Matrix3d& homography() const { return H_camera_to_bev_; }
  /// CV_8UC1 validity mask shared by all warped frames (do not modify).
  const cv::Mat& validMask() const { return valid_; }
  /// Fraction of BEV pixels the camera sees, in [0, 1].
  double visibleFraction() const { return visible_fraction_; }

 private:
  GroundPlaneCamera camera_;
  BevSpec spec_;
  Eigen::Matrix3d H_camera_to_bev_;
  cv::Mat map1_, map2_;  // fixed-point remap tables (CV_16SC2 + CV_16UC1)
  cv::Mat valid_;
  double visible_fraction_ = 0.0;
};

}  // namespace core
}  // namespace sterling
