#include "sterling/core/ground_renderer.hpp"

#include <opencv2/imgproc.hpp>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "eigen_cv.hpp"

namespace sterling {
namespace core {
namespace {

// warpPerspective stores source coordinates as 16-bit integers.
constexpr int kMaxTextureSide = 32000;


}  // namespace

void GroundTexture::validate() const {
  if (image.empty()) throw std::invalid_argument("GroundTexture.image is empty");
  if (image.type() != CV_8UC3) {
    throw std::invalid_argument("GroundTexture.image must be CV_8UC3, got " +
                                cv::typeToString(image.type()));
  }
  if (image.cols > kMaxTextureSide || image.rows > kMaxTextureSide) {
    std::ostringstream os;
    os << "GroundTexture.image is " << image.cols << " x " << image.rows << " px; each side must be <= "
       << kMaxTextureSide << " px (lower the resolution or render from a crop)";
    throw std::invalid_argument(os.str());
  }
  if (!std::isfinite(resolution) || resolution <= 0.0)
    throw std::invalid_argument("GroundTexture.resolution must be finite and > 0");
  if (!std::isfinite(x_min) || !std::isfinite(y_max))
    throw std::invalid_argument("GroundTexture.x_min and y_max must be finite");
}

Eigen::Matrix3d GroundTexture::worldToTexture() const {
  Eigen::Matrix3d m;
  m << resolution, 0.0, -x_min * resolution,  //
      0.0, -resolution, y_max * resolution,  //
      0.0, 0.0, 1.0;
  return m;
}

GroundRenderer::GroundRenderer(RenderOptions options) : options_(options) {
  if (!std::isfinite(options_.max_range) || options_.max_range < 0.0)
    throw std::invalid_argument("RenderOptions.max_range must be finite and >= 0 (0 = no limit)");
}

namespace {

// The base-frame ray of pixel (u, v) is d0 + u * du + v * dv: linear in the pixel, so every per-pixel
// quantity below is a few multiply-adds on scalars (this loop runs over every pixel of every frame).
struct RayPlane {
  Eigen::Vector3d d0, du, dv;
  explicit RayPlane(const GroundPlaneCamera& camera)
      : d0(camera.rayInBase(0.0, 0.0)),
        du(camera.rayInBase(1.0, 0.0) - d0),
        dv(camera.rayInBase(0.0, 1.0) - d0) {}
};

// 255 where the pixel's ray hits the ground within max_range (0 = unlimited); returns the first
// row that has any ground pixel (camera.height() if none).
int computeGroundMask(const GroundPlaneCamera& camera, double max_range, cv::Mat& mask) {
  mask.create(camera.height(), camera.width(), CV_8UC1);
  const RayPlane rp(camera);
  const double h2 = camera.height_above_ground() * camera.height_above_ground();
  const double r2 = max_range * max_range;
  int first = camera.height();
  for (int v = 0; v < camera.height(); ++v) {
    uint8_t* m = mask.ptr<uint8_t>(v);
    const double x0 = rp.d0.x() + v * rp.dv.x(), y0 = rp.d0.y() + v * rp.dv.y(), z0 = rp.d0.z() + v * rp.dv.z();
    bool any = false;
    for (int u = 0; u < camera.width(); ++u) {
      const double x = x0 + u * rp.du.x(), y = y0 + u * rp.du.y(), z = z0 + u * rp.du.z();
      // Hit distance h * |d| / -z <= max_range, squared to avoid the root.
      const bool ground = z < -1e-12 && (max_range <= 0.0 || h2 * (x * x + y * y + z * z) <= r2 * z * z);
      m[u] = ground ? 255 : 0;
      any |= ground;
    }
    if (any && first == camera.height()) first = v;
  }
  return first;
}

}  // namespace

cv::Mat GroundRenderer::groundMask(const GroundPlaneCamera& camera) const {
  if (!camera.hasImageSize())
    throw std::invalid_argument("GroundRenderer needs the camera image size (width and height > 0)");
  cv::Mat mask;
  computeGroundMask(camera, options_.max_range, mask);
  return mask;
}

cv::Mat GroundRenderer::render(const GroundPlaneCamera& camera, const GroundTexture& texture,
                               const Pose2D& world_from_base) const {
  texture.validate();
  if (!world_from_base.isFinite()) throw std::invalid_argument("GroundRenderer: the pose is not finite");
  if (!camera.hasImageSize())
    throw std::invalid_argument("GroundRenderer needs the camera image size (width and height > 0)");
  cv::Mat mask;
  const int first_ground_row = computeGroundMask(camera, options_.max_range, mask);

  cv::Mat out(camera.height(), camera.width(), CV_8UC3);
  if (first_ground_row < camera.height()) {
    // Warp only the rows that show ground: dst (u, v') of the ROI is (u, v' + first) of the image.
    Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
    shift(1, 2) = first_ground_row;
    const Eigen::Matrix3d camera_to_texture =
        texture.worldToTexture() * world_from_base.matrix() * camera.pixelToGround() * shift;
    const cv::Vec3b& o = options_.outside;
    cv::Mat roi = out.rowRange(first_ground_row, camera.height());
    cv::warpPerspective(texture.image, roi, detail::toCv(camera_to_texture), roi.size(),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(o[0], o[1], o[2]));
  }

  // Sky: blend horizon -> zenith colour by the ray's elevation (sqrt for a brighter horizon band).
  const RayPlane rp(camera);
  const float zen[3] = {float(options_.sky_zenith[0]), float(options_.sky_zenith[1]), float(options_.sky_zenith[2])};
  const float hor[3] = {float(options_.sky_horizon[0]), float(options_.sky_horizon[1]), float(options_.sky_horizon[2])};
  for (int v = 0; v < camera.height(); ++v) {
    const uint8_t* m = mask.ptr<uint8_t>(v);
    cv::Vec3b* px = out.ptr<cv::Vec3b>(v);
    const double x0 = rp.d0.x() + v * rp.dv.x(), y0 = rp.d0.y() + v * rp.dv.y(), z0 = rp.d0.z() + v * rp.dv.z();
    for (int u = 0; u < camera.width(); ++u) {
      if (m[u]) continue;
      const double x = x0 + u * rp.du.x(), y = y0 + u * rp.du.y(), z = z0 + u * rp.du.z();
      const float s = z > 0.0 ? static_cast<float>(std::sqrt(z / std::sqrt(x * x + y * y + z * z))) : 0.0f;
      for (int c = 0; c < 3; ++c) px[u][c] = cv::saturate_cast<uint8_t>(hor[c] + (zen[c] - hor[c]) * s);
    }
  }
  return out;
}

}  // namespace core
}  // namespace sterling
