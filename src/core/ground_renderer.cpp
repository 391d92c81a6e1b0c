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

cv::Mat GroundRenderer::groundMask(const GroundPlaneCamera& camera) const {
  if (!camera.hasImageSize())
    throw std::invalid_argument("GroundRenderer needs the camera image size (width and height > 0)");
  cv::Mat mask(camera.height(), camera.width(), CV_8UC1);
  const double h = camera.height_above_ground();
  const double max_r = options_.max_range;
  // The base-frame ray of pixel (u, v) is d = d0 + u * du + v * dv.
  const Eigen::Vector3d d0 = camera.rayInBase(0.0, 0.0);
  const Eigen::Vector3d du = camera.rayInBase(1.0, 0.0) - d0;
  const Eigen::Vector3d dv = camera.rayInBase(0.0, 1.0) - d0;
  for (int v = 0; v < camera.height(); ++v) {
    uint8_t* m = mask.ptr<uint8_t>(v);
    const Eigen::Vector3d row = d0 + v * dv;
    for (int u = 0; u < camera.width(); ++u) {
      const Eigen::Vector3d d = row + u * du;
      bool ground = d.z() < -1e-12;
      // Distance to the hit point: h * |d| / -d.z; compare squared to avoid sqrt.
      if (ground && max_r > 0.0) ground = h * h * d.squaredNorm() <= max_r * max_r * d.z() * d.z();
      m[u] = ground ? 255 : 0;
    }
  }
  return mask;
}

cv::Mat GroundRenderer::render(const GroundPlaneCamera& camera, const GroundTexture& texture,
                               const Pose2D& world_from_base) const {
  texture.validate();
  if (!world_from_base.isFinite()) throw std::invalid_argument("GroundRenderer: the pose is not finite");
  const cv::Mat mask = groundMask(camera);

  const Eigen::Matrix3d camera_to_texture =
      texture.worldToTexture() * world_from_base.matrix() * camera.pixelToGround();
  const cv::Vec3b& o = options_.outside;
  cv::Mat out;
  cv::warpPerspective(texture.image, out, detail::toCv(camera_to_texture),
                      cv::Size(camera.width(), camera.height()), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT, cv::Scalar(o[0], o[1], o[2]));

  // Sky: blend horizon -> zenith colour by the ray's elevation (sqrt for a brighter horizon band).
  const Eigen::Vector3d d0 = camera.rayInBase(0.0, 0.0);
  const Eigen::Vector3d du = camera.rayInBase(1.0, 0.0) - d0;
  const Eigen::Vector3d dv = camera.rayInBase(0.0, 1.0) - d0;
  const cv::Vec3f zen(options_.sky_zenith), hor(options_.sky_horizon);
  for (int v = 0; v < camera.height(); ++v) {
    const uint8_t* m = mask.ptr<uint8_t>(v);
    cv::Vec3b* px = out.ptr<cv::Vec3b>(v);
    const Eigen::Vector3d row = d0 + v * dv;
    for (int u = 0; u < camera.width(); ++u) {
      if (m[u]) continue;
      const Eigen::Vector3d d = row + u * du;
      const double s = d.z() > 0.0 ? std::sqrt(d.z() / d.norm()) : 0.0;  // sin(elevation)^0.5
      const cv::Vec3f c = hor + (zen - hor) * static_cast<float>(s);
      px[u] = cv::Vec3b(cv::saturate_cast<uint8_t>(c[0]), cv::saturate_cast<uint8_t>(c[1]),
                        cv::saturate_cast<uint8_t>(c[2]));
    }
  }
  return out;
}

}  // namespace core
}  // namespace sterling
