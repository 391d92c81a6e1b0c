#include "sterling/core/viewpoint_buffer.hpp"

#include <opencv2/imgproc.hpp>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "eigen_cv.hpp"

namespace sterling {
namespace core {
namespace {

// Odometry accumulates rounding: 0.7 - 0.6 is 0.09999999999999998 m, which is "0.1 m of travel".
constexpr double kTravelTolerance = 1e-9;  // m

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }


}  // namespace

void ViewpointBufferParams::validate() const {
  if (!std::isfinite(min_travel) || min_travel < 0.0)
    fail("ViewpointBufferParams.min_travel must be finite and >= 0 m");
  if (max_frames < 1) fail("ViewpointBufferParams.max_frames must be >= 1");
  if (!std::isfinite(max_distance) || max_distance <= 0.0)
    fail("ViewpointBufferParams.max_distance must be finite and > 0 m");
}

void PatchSpec::validate() const {
  if (side_px < 2 || side_px > 4096) fail("PatchSpec.side_px must be in [2, 4096] px");
  if (!std::isfinite(side_m) || side_m <= 0.0) fail("PatchSpec.side_m must be finite and > 0 m");
  if (!std::isfinite(min_valid_fraction) || min_valid_fraction < 0.0 || min_valid_fraction > 1.0)
    fail("PatchSpec.min_valid_fraction must be in [0, 1]");
}

Eigen::Matrix3d PatchSpec::patchToLocal() const {
  const double k = side_px / side_m;  // px/m
  const double off = side_m / 2.0 - 0.5 / k;
  Eigen::Matrix3d m;
  m << 0.0, -1.0 / k, off,  //
      -1.0 / k, 0.0, off,  //
      0.0, 0.0, 1.0;
  return m;
}

ViewpointBuffer::ViewpointBuffer(const BevSpec& bev, const ViewpointBufferParams& params,
                                 const PatchSpec& patch)
    : bev_(bev), params_(params), patch_(patch) {
  bev_.validate();
  params_.validate();
  patch_.validate();
}

ViewpointBuffer::AddResult ViewpointBuffer::add(double stamp, const Pose2D& pose, const cv::Mat& bev,
                                                const cv::Mat& valid) {
  if (!std::isfinite(stamp)) fail("ViewpointBuffer::add: the stamp is not finite");
  if (!pose.isFinite()) fail("ViewpointBuffer::add: the pose is not finite");
  if (bev.empty() || bev.cols != bev_.width() || bev.rows != bev_.height()) {
    std::ostringstream os;
    os << "ViewpointBuffer::add: BEV image is " << bev.cols << " x " << bev.rows
       << " px, the BEV spec says " << bev_.width() << " x " << bev_.height() << " px";
    fail(os.str());
  }
  if (valid.type() != CV_8UC1 || valid.size() != bev.size())
    fail("ViewpointBuffer::add: the validity mask must be CV_8UC1 of the BEV image's size");
  // Patches of one sample are cut from every kept frame into one array: the frames must agree
  // (after a time jump the buffer starts again, and any type may start it).
  if (!frames_.empty() && !(stamp < frames_.back().stamp) && bev.type() != frames_.front().image.type()) {
    std::ostringstream os;
    os << "ViewpointBuffer::add: BEV image has " << bev.channels() << " channel(s) of depth " << bev.depth()
       << ", the buffered frames " << frames_.front().image.channels() << " of depth " << frames_.front().image.depth();
    fail(os.str());
  }

  AddResult result = AddResult::kAdded;
  if (!frames_.empty()) {
    if (stamp < frames_.back().stamp) {
      frames_.clear();
      result = AddResult::kResetTimeJump;
    } else if (frames_.back().pose.distanceTo(pose) < params_.min_travel - kTravelTolerance) {
      return AddResult::kTooClose;
    }
  }
  frames_.push_back(BevFrame{stamp, pose, bev, valid});
  while (frames_.size() > static_cast<std::size_t>(params_.max_frames)) frames_.pop_front();
  for (auto it = frames_.begin(); it != frames_.end();) {
    it = it->pose.distanceTo(pose) > params_.max_distance ? frames_.erase(it) : it + 1;
  }
  return result;
}

Eigen::Matrix3d ViewpointBuffer::patchToFrameBev(const Pose2D& frame_pose, const Pose2D& query) const {
  return bev_.groundToBev() * frame_pose.inverse().matrix() * query.matrix() * patch_.patchToLocal();
}

Patch ViewpointBuffer::cut(const BevFrame& frame, const Pose2D& query) const {
  if (!query.isFinite()) fail("ViewpointBuffer: the query pose is not finite");
  const cv::Mat m = detail::toCv(patchToFrameBev(frame.pose, query));
  const cv::Size size(patch_.side_px, patch_.side_px);
  Patch p;
  cv::Mat valid;
  cv::warpPerspective(frame.valid, valid, m, size, cv::INTER_NEAREST | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::warpPerspective(frame.image, p.image, m, size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_CONSTANT, cv::Scalar::all(0));
  p.image.setTo(cv::Scalar::all(0), valid == 0);
  p.valid_fraction = static_cast<double>(cv::countNonZero(valid)) / (size.area());
  p.source_stamp = frame.stamp;
  p.source_pose = frame.pose;
  p.distance = frame.pose.distanceTo(query);
  return p;
}

std::vector<Patch> ViewpointBuffer::patchesAt(const Pose2D& query) const {
  if (!query.isFinite()) fail("ViewpointBuffer: the query pose is not finite");
  std::vector<Patch> out;
  for (auto it = frames_.rbegin(); it != frames_.rend(); ++it) {
    if (it->pose.distanceTo(query) > params_.max_distance) continue;
    Patch p = cut(*it, query);
    if (p.valid_fraction >= patch_.min_valid_fraction) out.push_back(std::move(p));
  }
  return out;
}

}  // namespace core
}  // namespace sterling
