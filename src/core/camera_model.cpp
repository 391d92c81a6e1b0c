#include "sterling/core/camera_model.hpp"

#include <Eigen/LU>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace sterling {
namespace core {
namespace {

constexpr int kMaxBevSide = 16384;  // px; far beyond any sensible BEV, keeps remap tables sane
// px in all: 4096 x 4096 (48 MB of BGR, 16 times the 8 m x 8 m view at 128 px/m); a 16384 x 16384
// BEV passed the side limit and cost each nodelet about 4 GB of remap tables and 800 MB per message.
constexpr double kMaxBevPixels = 4096.0 * 4096.0;

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

void requireFinitePositive(double v, const char* name) {
  if (!std::isfinite(v) || v <= 0.0) {
    std::ostringstream os;
    os << "BevSpec." << name << " must be finite and > 0, got " << v;
    fail(os.str());
  }
}

}  // namespace

int BevSpec::width() const { return static_cast<int>(std::lround(2.0 * half_width * resolution)); }
int BevSpec::height() const { return static_cast<int>(std::lround((x_max - x_min) * resolution)); }

void BevSpec::validate() const {
  requireFinitePositive(resolution, "resolution");
  requireFinitePositive(half_width, "half_width");
  if (!std::isfinite(x_min) || !std::isfinite(x_max)) fail("BevSpec.x_min and x_max must be finite");
  if (x_max <= x_min) {
    std::ostringstream os;
    os << "BevSpec.x_max (" << x_max << " m) must be greater than x_min (" << x_min << " m)";
    fail(os.str());
  }
  // The sizes in px are judged before they are rounded to int: 1.6e16 px wrapped around to a "valid" 480.
  const double w = 2.0 * half_width * resolution, h = (x_max - x_min) * resolution;
  if (!(w < kMaxBevSide + 0.5 && h < kMaxBevSide + 0.5) || width() < 1 || height() < 1) {
    std::ostringstream os;
    os << "BevSpec gives a " << std::round(w) << " x " << std::round(h) << " px image; each side must be in [1, "
       << kMaxBevSide << "] px (check resolution, half_width, x_min, x_max)";
    fail(os.str());
  }
  if (!(static_cast<double>(width()) * height() <= kMaxBevPixels)) {
    std::ostringstream os;
    os << "BevSpec gives a " << width() << " x " << height() << " px image; at most "
       << static_cast<long long>(kMaxBevPixels) << " px in all (check resolution, half_width, x_min, x_max)";
    fail(os.str());
  }
}

Eigen::Matrix3d BevSpec::bevToGround() const {
  Eigen::Matrix3d a;
  a << 0.0, -1.0 / resolution, x_max,  //
      -1.0 / resolution, 0.0, half_width,  //
      0.0, 0.0, 1.0;
  return a;
}

Eigen::Matrix3d BevSpec::groundToBev() const {
  Eigen::Matrix3d a;
  a << 0.0, -resolution, half_width * resolution,  //
      -resolution, 0.0, x_max * resolution,  //
      0.0, 0.0, 1.0;
  return a;
}

GroundPlaneCamera::GroundPlaneCamera(const Eigen::Matrix3d& K, const Eigen::Matrix4d& T_base_camera,
                                     int width, int height)
    : K_(K), T_base_camera_(T_base_camera), width_(width), height_(height) {
  if (!K.allFinite()) fail("camera intrinsics K contain a non-finite value");
  if (!(K(0, 0) > 0.0) || !(K(1, 1) > 0.0)) {
    std::ostringstream os;
    os << "camera intrinsics need fx > 0 and fy > 0, got fx=" << K(0, 0) << " fy=" << K(1, 1);
    fail(os.str());
  }
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || std::abs(K(2, 2) - 1.0) > 1e-9)
    fail("camera intrinsics K must be upper triangular with K(2,2) = 1");
  if (!T_base_camera.allFinite()) fail("T_base_camera contains a non-finite value");
  if ((T_base_camera.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    fail("T_base_camera's last row must be [0 0 0 1]");
  R_base_camera_ = T_base_camera.topLeftCorner<3, 3>();
  const double orth = (R_base_camera_.transpose() * R_base_camera_ - Eigen::Matrix3d::Identity())
                          .cwiseAbs()
                          .maxCoeff();
  if (orth > 1e-6 || R_base_camera_.determinant() < 0.0)
    fail("T_base_camera's rotation is not a proper rotation matrix (orthonormal, det +1)");
  if (width < 0 || height < 0 || (width == 0) != (height == 0)) {
    std::ostringstream os;
    os << "camera image size must be positive (or 0 x 0 for unknown), got " << width << " x " << height;
    fail(os.str());
  }
  if (!(height_above_ground() > 0.0)) {
    std::ostringstream os;
    os << "the camera must be above the ground plane (z > 0 in base_link), got z = "
       << height_above_ground() << " m";
    fail(os.str());
  }
  K_inv_ = K_.inverse();
  const Eigen::Matrix3d R_camera_base = R_base_camera_.transpose();
  const Eigen::Vector3d t_camera_base = -R_camera_base * T_base_camera.topRightCorner<3, 1>();
  Eigen::Matrix3d rt;
  rt.col(0) = R_camera_base.col(0);
  rt.col(1) = R_camera_base.col(1);
  rt.col(2) = t_camera_base;
  H_ground_to_pixel_ = K_ * rt;
  // det(rt) = -height, so the inverse exists for any camera above the ground.
  H_pixel_to_ground_ = H_ground_to_pixel_.inverse();
}

std::optional<Eigen::Vector2d> GroundPlaneCamera::project(const Eigen::Vector3d& p_base) const {
  const Eigen::Vector3d p_cam = R_base_camera_.transpose() *
                                (p_base - T_base_camera_.topRightCorner<3, 1>());
  if (!(p_cam.z() > 1e-9)) return std::nullopt;
  const Eigen::Vector3d uvw = K_ * p_cam;
  return Eigen::Vector2d(uvw.x() / uvw.z(), uvw.y() / uvw.z());
}

Eigen::Vector3d GroundPlaneCamera::rayInBase(double u, double v) const {
  return R_base_camera_ * (K_inv_ * Eigen::Vector3d(u, v, 1.0));
}

std::optional<Eigen::Vector2d> GroundPlaneCamera::groundPointOfPixel(double u, double v) const {
  const Eigen::Vector3d d = rayInBase(u, v);
  if (!(d.z() < -1e-12)) return std::nullopt;
  const double s = -height_above_ground() / d.z();
  const Eigen::Vector3d c = T_base_camera_.topRightCorner<3, 1>();
  return Eigen::Vector2d(c.x() + s * d.x(), c.y() + s * d.y());
}

bool GroundPlaneCamera::inImage(double u, double v) const {
  if (!hasImageSize()) throw std::logic_error("GroundPlaneCamera::inImage: the image size is unknown");
  return u >= 0.0 && v >= 0.0 && u <= width_ - 1.0 && v <= height_ - 1.0;
}

Eigen::Matrix3d bevHomography(const GroundPlaneCamera& camera, const BevSpec& spec) {
  spec.validate();
  // Is any part of the region in front of the camera? Sample a grid of ground points.
  const Eigen::Matrix3d bev_to_pixel = camera.groundToPixel() * spec.bevToGround();
  bool any_in_front = false;
  for (int i = 0; i <= 8 && !any_in_front; ++i)
    for (int j = 0; j <= 8 && !any_in_front; ++j) {
      const Eigen::Vector3d p =
          bev_to_pixel * Eigen::Vector3d(spec.width() * i / 8.0, spec.height() * j / 8.0, 1.0);
      any_in_front = p.z() > 1e-9;
    }
  if (!any_in_front)
    fail("the whole BEV region lies behind the camera (is the camera looking at the sky or backwards?)");
  Eigen::Matrix3d h = spec.groundToBev() * camera.pixelToGround();
  if (std::abs(h(2, 2)) > 1e-12) h /= h(2, 2);
  return h;
}

bool isRectifiedTopic(const std::string& topic) { return topic.find("rect") != std::string::npos; }

CameraInfoIntrinsics intrinsicsFromCameraInfo(const double* K9, const double* P12, const double* D, std::size_t n_d,
                                              bool rectified) {
  CameraInfoIntrinsics out;
  out.from_P = rectified && P12[0] > 0.0 && P12[5] > 0.0 && std::isfinite(P12[0]) && std::isfinite(P12[5]);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.K(r, c) = out.from_P ? P12[4 * r + c] : K9[3 * r + c];
  for (std::size_t i = 0; i < n_d; ++i)
    if (D[i] != 0.0) out.distorted = true;  // NaN counts too: nothing says the image is undistorted
  return out;
}

}  // namespace core
}  // namespace sterling
