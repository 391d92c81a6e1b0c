#include "sterling/core/bev_projector.hpp"

#include <opencv2/imgproc.hpp>
#include <climits>
#include <sstream>
#include <stdexcept>

namespace sterling {
namespace core {

BevProjector::BevProjector(const GroundPlaneCamera& camera, const BevSpec& spec)
    : camera_(camera), spec_(spec) {
  spec_.validate();
  if (!camera_.hasImageSize())
    throw std::invalid_argument("BevProjector needs the camera image size (width and height > 0)");
  // The fixed-point remap tables hold pixel coordinates in 16 bits and cv::remap asserts that the source
  // is smaller than SHRT_MAX per side: a larger camera would be mis-sampled, then throw cv::Exception in
  // warp() (found by fuzzing). Refused here, with the size.
  if (camera_.width() >= SHRT_MAX || camera_.height() >= SHRT_MAX) {
    std::ostringstream os;
    os << "BevProjector: a " << camera_.width() << " x " << camera_.height()
       << " px camera is too large (each side must be below " << SHRT_MAX << " px, OpenCV's remap limit)";
    throw std::invalid_argument(os.str());
  }
  H_camera_to_bev_ = bevHomography(camera_, spec_);

  const int w = spec_.width(), h = spec_.height();
  cv::Mat map_x(h, w, CV_32FC1), map_y(h, w, CV_32FC1);
  valid_ = cv::Mat::zeros(h, w, CV_8UC1);
  const Eigen::Matrix3d bev_to_pixel = camera_.groundToPixel() * spec_.bevToGround();
  const double max_u = camera_.width() - 1.0, max_v = camera_.height() - 1.0;
  std::size_t visible = 0;
  for (int r = 0; r < h; ++r) {
    float* mx = map_x.ptr<float>(r);
    float* my = map_y.ptr<float>(r);
    uint8_t* ok = valid_.ptr<uint8_t>(r);
    for (int c = 0; c < w; ++c) {
      const Eigen::Vector3d p = bev_to_pixel * Eigen::Vector3d(c, r, 1.0);
      mx[c] = -1.0f;
      my[c] = -1.0f;
      if (!(p.z() > 1e-9)) continue;  // behind the camera
      const double u = p.x() / p.z(), v = p.y() / p.z();
      if (u < 0.0 || v < 0.0 || u > max_u || v > max_v) continue;
      mx[c] = static_cast<float>(u);
      my[c] = static_cast<float>(v);
      ok[c] = 255;
      ++visible;
    }
  }
  if (visible == 0)
    throw std::invalid_argument(
        "BevProjector: the camera sees none of the BEV region (camera looking at the sky, or the "
        "region is outside its field of view)");
  visible_fraction_ = static_cast<double>(visible) / (static_cast<double>(w) * h);
  cv::convertMaps(map_x, map_y, map1_, map2_, CV_16SC2);
}

BevImage BevProjector::warp(const cv::Mat& image) const {
  if (image.empty()) throw std::invalid_argument("BevProjector::warp: the image is empty");
  if (image.cols != camera_.width() || image.rows != camera_.height()) {
    std::ostringstream os;
    os << "BevProjector::warp: image is " << image.cols << " x " << image.rows
       << " px but the camera model is " << camera_.width() << " x " << camera_.height() << " px";
    throw std::invalid_argument(os.str());
  }
  const int depth = image.depth(), ch = image.channels();
  if ((depth != CV_8U && depth != CV_16U && depth != CV_32F) || (ch != 1 && ch != 3 && ch != 4)) {
    std::ostringstream os;
    os << "BevProjector::warp: unsupported image type " << cv::typeToString(image.type())
       << " (8U, 16U or 32F with 1, 3 or 4 channels)";
    throw std::invalid_argument(os.str());
  }
  BevImage out;
  cv::remap(image, out.image, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  out.valid = valid_;
  return out;
}

}  // namespace core
}  // namespace sterling
