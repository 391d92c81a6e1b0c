// Camera model and BEV: GroundPlaneCamera from arbitrary K, pose and image size, BevSpec
// validation, bevHomography and BevProjector (tables + one warp) from arbitrary specs.
// Contract: construction and bevHomography throw std::invalid_argument or succeed; a projector's
// output has the spec's size and the input's type.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>

#include "fuzz_common.hpp"
#include "sterling/core/bev_projector.hpp"
#include "sterling/core/camera_model.hpp"

using namespace sterling;

namespace {

Eigen::Matrix4d pose(fuzz::Input& in) {
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  if (in.u8() >= 0xe0) {  // any 16 numbers (mostly not a rigid transform)
    for (int i = 0; i < 16; ++i) t(i / 4, i % 4) = in.real(-2.0, 2.0);
    return t;
  }
  // A forward camera (optical z along base x) turned by roll, pitch, yaw, at (x, y, z).
  Eigen::Matrix3d level;
  level.col(0) = Eigen::Vector3d(0, -1, 0);
  level.col(1) = Eigen::Vector3d(0, 0, -1);
  level.col(2) = Eigen::Vector3d(1, 0, 0);
  const double roll = in.real(-M_PI, M_PI), pitch = in.real(-M_PI, M_PI), yaw = in.real(-M_PI, M_PI);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix() *
                            level;
  t.topLeftCorner<3, 3>() = r;
  const double x = in.real(-2.0, 2.0), y = in.real(-2.0, 2.0), z = in.real(-0.5, 3.0);
  t.topRightCorner<3, 1>() = Eigen::Vector3d(x, y, z);
  return t;
}

core::BevSpec bevSpec(fuzz::Input& in) {
  core::BevSpec s;
  s.resolution = in.real(1.0, 200.0);
  s.x_min = in.real(-2.0, 3.0);
  s.x_max = in.real(0.0, 10.0);
  s.half_width = in.real(0.1, 5.0);
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  Eigen::Matrix3d K;
  K << in.real(1.0, 2000.0), in.real(-5.0, 5.0), in.real(-100.0, 1000.0),  //
      0.0, in.real(1.0, 2000.0), in.real(-100.0, 1000.0),                  //
      0.0, 0.0, 1.0;
  if (in.u8() >= 0xf0) {  // break a fixed entry
    const int r = in.u8() % 3, c = in.u8() % 3;
    K(r, c) = in.real(-1.0, 1.0);
  }
  const Eigen::Matrix4d T = pose(in);
  const int width = in.integer(0, 400), height = in.integer(0, 400);

  const core::BevSpec spec = bevSpec(in);
  bool spec_ok = true;
  try {
    spec.validate();
  } catch (const std::invalid_argument&) {
    spec_ok = false;
  }
  if (spec_ok) {
    // The pixel counts are what the metres say (no int wrap-around on the way).
    const double w = 2.0 * spec.half_width * spec.resolution, h = (spec.x_max - spec.x_min) * spec.resolution;
    FUZZ_CHECK(spec.width() >= 1 && spec.height() >= 1 && spec.width() <= 16384 && spec.height() <= 16384,
               "%d x %d px", spec.width(), spec.height());
    FUZZ_CHECK(std::abs(w - spec.width()) <= 0.5 + 1e-6 && std::abs(h - spec.height()) <= 0.5 + 1e-6,
               "spec says %.17g x %.17g px, width()/height() give %d x %d", w, h, spec.width(), spec.height());
  }

  std::optional<core::GroundPlaneCamera> cam;
  try {
    cam.emplace(K, T, width, height);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  FUZZ_CHECK(cam->height_above_ground() > 0.0, "camera at z = %g accepted", cam->height_above_ground());
  // Queries on arbitrary points and pixels must not fail.
  // (Arguments are read into named values first: the order of reads must not depend on the compiler.)
  const double px = in.real(-10.0, 10.0), py = in.real(-10.0, 10.0), pz = in.real(-1.0, 1.0);
  if (const auto uv = cam->project(Eigen::Vector3d(px, py, pz))) (void)cam->groundPointOfPixel(uv->x(), uv->y());
  const double u = in.real(-100.0, 1000.0), v = in.real(-100.0, 1000.0);
  (void)cam->groundPointOfPixel(u, v);
  (void)cam->rayInBase(u, v);
  if (cam->hasImageSize()) (void)cam->inImage(u, v);
  if (!spec_ok) return 0;

  try {
    (void)core::bevHomography(*cam, spec);
  } catch (const std::invalid_argument&) {
  }
  // Projector tables are width x height of the spec: keep runs fast.
  if (!cam->hasImageSize() || static_cast<long>(spec.width()) * spec.height() > 200L * 200L) return 0;
  std::optional<core::BevProjector> proj;
  try {
    proj.emplace(*cam, spec);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  FUZZ_CHECK(proj->visibleFraction() > 0.0 && proj->visibleFraction() <= 1.0, "visible fraction %g",
             proj->visibleFraction());
  FUZZ_CHECK(proj->validMask().rows == spec.height() && proj->validMask().cols == spec.width() &&
                 proj->validMask().type() == CV_8UC1,
             "mask %d x %d", proj->validMask().cols, proj->validMask().rows);

  static const int kTypes[] = {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_32FC3, CV_8UC2, CV_64FC1, CV_16SC3};
  const int type = kTypes[in.u8() % 8];
  const bool supported = type != CV_8UC2 && type != CV_64FC1 && type != CV_16SC3;
  int rows = height, cols = width;
  if (in.u8() >= 0xf0) {
    rows = in.integer(0, 400);
    cols = in.integer(0, 400);
  }
  if (rows < 0 || cols < 0 || static_cast<long>(rows) * cols > 400L * 400L) return 0;
  cv::Mat image(rows, cols, type, cv::Scalar::all(0));
  const std::vector<std::uint8_t> fill = in.bytes(image.total() * image.elemSize());
  if (!fill.empty() && image.isContinuous()) std::memcpy(image.data, fill.data(), fill.size());
  try {
    const core::BevImage out = proj->warp(image);
    FUZZ_CHECK(supported && rows == height && cols == width, "warp accepted a %d x %d image of type %d", cols, rows,
               type);
    FUZZ_CHECK(out.image.rows == spec.height() && out.image.cols == spec.width() && out.image.type() == type,
               "warp gave %d x %d of type %d", out.image.cols, out.image.rows, out.image.type());
  } catch (const std::invalid_argument&) {
    FUZZ_CHECK(!supported || rows != height || cols != width || image.empty(), "warp refused a valid image");
  }
  return 0;
}
