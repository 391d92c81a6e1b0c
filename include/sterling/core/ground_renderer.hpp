// Renders what a pinhole camera sees of a textured flat ground plane (the inverse of the BEV
// warp); the simulator draws its camera frames with it.
#pragma once

#include <opencv2/core.hpp>

#include "sterling/core/camera_model.hpp"
#include "sterling/core/se2.hpp"

namespace sterling {
namespace core {

/// A top-down colour image of the ground in the world (or odom) frame.
/// Texture pixel convention: column = (x - x_min) * resolution, row = (y_max - y) * resolution
/// (north-up map: +x to the right, +y up), OpenCV pixel centres.
struct GroundTexture {
  cv::Mat image;            ///< CV_8UC3
  double resolution = 0.0;  ///< px/m
  double x_min = 0.0;       ///< m, world x of column 0
  double y_max = 0.0;       ///< m, world y of row 0

  /// Throws std::invalid_argument naming the field that is wrong.
  void validate() const;
  /// world (x, y, 1) -> texture (column, row, 1).
  Eigen::Matrix3d worldToTexture() const;
};

struct RenderOptions {
  cv::Vec3b sky_zenith{235, 200, 150};   ///< colour (same channel order as the texture) straight up
  cv::Vec3b sky_horizon{250, 235, 220};  ///< colour at the horizon
  cv::Vec3b outside{90, 90, 90};         ///< ground outside the texture
  double max_range = 60.0;  ///< m; ground farther than this from the camera is drawn as sky
                            ///< (0 = no limit). Avoids aliasing noise near the horizon.
};

class GroundRenderer {
 public:
  explicit GroundRenderer(RenderOptions options = {});

  /// Camera image (camera.height() x camera.width(), CV_8UC3) of `texture` seen from the robot
  /// at `world_from_base`. Pixels whose ray misses the ground (or passes max_range) are sky.
  /// @throws std::invalid_argument when the camera has no image size or the texture is invalid.
  cv::Mat render(const GroundPlaneCamera& camera, const GroundTexture& texture,
                 const Pose2D& world_from_base) const;

  /// CV_8UC1 mask, 255 where the camera sees ground within max_range.
  cv::Mat groundMask(const GroundPlaneCamera& camera) const;

  const RenderOptions& options() const { return options_; }

 private:
  RenderOptions options_;
};

}  // namespace core
}  // namespace sterling
