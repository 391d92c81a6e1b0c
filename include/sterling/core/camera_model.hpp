// Ground-plane pinhole camera and the bird's-eye-view (BEV) pixel convention. ROS-free.
//
// Frames (REP-103): base_link is a footprint frame, x forward, y left, z up, the ground is its
// plane z = 0. The camera's optical frame has z forward, x right, y down. Pixel coordinates
// follow OpenCV: integer coordinates are pixel centres, (0, 0) is the centre of the top-left
// pixel, and intrinsics K are in the same convention (as in sensor_msgs/CameraInfo).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>

namespace sterling {
namespace core {

/// The region of ground a BEV image covers and its scale.
///
/// BEV pixel convention (fixed): column = (half_width - y) * resolution,
/// row = (x_max - x) * resolution, for a ground point (x, y) in base_link. The image is top-down,
/// forward is up, the robot sits at the bottom centre (when x_min = 0). Its size is
/// round(2 * half_width * resolution) columns by round((x_max - x_min) * resolution) rows.
struct BevSpec {
  double resolution = 128.0;  ///< px/m; 128 makes the paper's 64 px patch exactly 0.5 m
  double x_min = 0.0;         ///< m, nearest ground distance ahead of base_link shown
  double x_max = 5.0;         ///< m, farthest ground distance ahead of base_link shown
  double half_width = 2.5;    ///< m, lateral extent to each side of base_link

  int width() const;   ///< px
  int height() const;  ///< px
  /// Throws std::invalid_argument naming the field when a value is non-finite or out of range.
  void validate() const;
  /// (column, row, 1) -> ground (x, y, 1) in base_link.
  Eigen::Matrix3d bevToGround() const;
  /// ground (x, y, 1) in base_link -> (column, row, 1).
  Eigen::Matrix3d groundToBev() const;
};

/// A pinhole camera above a flat ground plane.
class GroundPlaneCamera {
 public:
  /// @param K 3x3 intrinsics (fx, fy > 0, finite, K(2,:) = [0 0 1]).
  /// @param T_base_camera 4x4 rigid transform mapping optical-frame points to base_link.
  /// @param width, height image size in px; 0 x 0 means "unknown" (homographies still work,
  ///        visibility tests that need the image bounds throw).
  /// @throws std::invalid_argument for non-finite or malformed K, a non-rigid transform, a
  ///         negative size, or a camera that is not above the ground (height <= 0).
  GroundPlaneCamera(const Eigen::Matrix3d& K, const Eigen::Matrix4d& T_base_camera, int width = 0,
                    int height = 0);

  const Eigen::Matrix3d& K() const { return K_; }
  const Eigen::Matrix4d& baseFromCamera() const { return T_base_camera_; }
  int width() const { return width_; }
  int height() const { return height_; }
  bool hasImageSize() const { return width_ > 0 && height_ > 0; }
  /// Height of the optical centre above the ground, m.
  double height_above_ground() const { return T_base_camera_(2, 3); }

  /// Homography mapping ground (x, y, 1) in base_link to homogeneous pixels (u, v, w). For a
  /// point in front of the camera w > 0 (w is its depth along the optical axis).
  const Eigen::Matrix3d& groundToPixel() const { return H_ground_to_pixel_; }
  /// Inverse of groundToPixel(): pixel (u, v, 1) -> homogeneous ground point.
  const Eigen::Matrix3d& pixelToGround() const { return H_pixel_to_ground_; }

  /// Projects a point given in base_link; empty when it is not in front of the camera.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_base) const;
  /// Intersects the ray of pixel (u, v) with the ground; empty when the ray does not go down
  /// (the pixel shows sky).
  std::optional<Eigen::Vector2d> groundPointOfPixel(double u, double v) const;
  /// Ray direction of pixel (u, v) in base_link (not normalised).
  Eigen::Vector3d rayInBase(double u, double v) const;
  /// True when (u, v) lies inside the image, i.e. in [0, width-1] x [0, height-1].
  bool inImage(double u, double v) const;

 private:
  Eigen::Matrix3d K_;
  Eigen::Matrix4d T_base_camera_;
  int width_;
  int height_;
  Eigen::Matrix3d R_base_camera_;
  Eigen::Matrix3d K_inv_;
  Eigen::Matrix3d H_ground_to_pixel_;
  Eigen::Matrix3d H_pixel_to_ground_;
};

/// Homography mapping homogeneous camera pixels (u, v, 1) to BEV pixels (column, row, 1),
/// normalised so that H(2, 2) = 1 when possible.
/// @throws std::invalid_argument when the spec is invalid or the whole BEV region lies behind
///         the camera (e.g. a camera looking at the sky).
Eigen::Matrix3d bevHomography(const GroundPlaneCamera& camera, const BevSpec& spec);

/// The intrinsics a BEV of a sensor_msgs/CameraInfo's image needs (one rule for the BEV nodelet
/// and `extract`). For a rectified image (`rectified`: its topic's name holds "rect", image_proc's
/// image_rect, image_rect_color) P's left 3 x 3 when P is set (P[0], P[5] > 0): the rectified
/// image's camera. For a raw image K, the raw lens' pinhole part (P would be another camera's:
/// its focal length and centre differ when the lens is distorted). `distorted` when D has a
/// non-zero coefficient: the BEV assumes an undistorted image, so the raw image of such a camera
/// gives a distorted BEV (worse towards the image's edges).
struct CameraInfoIntrinsics {
  Eigen::Matrix3d K = Eigen::Matrix3d::Zero();
  bool from_P = false;
  bool distorted = false;
};
CameraInfoIntrinsics intrinsicsFromCameraInfo(const double* K9, const double* P12, const double* D, std::size_t n_d,
                                              bool rectified);
/// True when an image topic's name says it is rectified (holds "rect"; image_proc's convention).
bool isRectifiedTopic(const std::string& topic);

}  // namespace core
}  // namespace sterling
