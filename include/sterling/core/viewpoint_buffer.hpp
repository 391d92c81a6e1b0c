// Keeps recent BEV frames with the odometry pose they were taken at, and cuts the patch of ground
// under a later pose out of each of them: the same terrain seen from several earlier viewpoints
// (the paper's Sec. 3.1; the terrain under the robot is never visible from where it stands).
#pragma once

#include <opencv2/core.hpp>
#include <deque>
#include <vector>

#include "sterling/core/camera_model.hpp"
#include "sterling/core/se2.hpp"

namespace sterling {
namespace core {

struct ViewpointBufferParams {
  double min_travel = 0.1;   ///< m; a frame is kept when the robot moved this far since the last
  int max_frames = 20;       ///< frames kept at most (oldest dropped first)
  double max_distance = 2.0; ///< m; frames farther than this from the query pose are not used,
                             ///< and frames farther than this from the newest one are dropped
  void validate() const;     ///< throws std::invalid_argument naming the field
};

/// The ground square under a pose, as a patch image.
/// Patch pixel convention (same orientation as the BEV: the pose's forward is up, left is left):
/// column = (side_m/2 - y) * side_px/side_m - 0.5, row = (side_m/2 - x) * side_px/side_m - 0.5
/// for (x, y) in the query pose's frame, so the patch covers exactly the square.
struct PatchSpec {
  int side_px = 64;                 ///< px
  double side_m = 0.5;              ///< m (the robot's footprint in the paper)
  double min_valid_fraction = 0.5;  ///< patches with fewer valid pixels are rejected
  void validate() const;            ///< throws std::invalid_argument naming the field
  /// patch (column, row, 1) -> (x, y, 1) in the query pose's frame.
  Eigen::Matrix3d patchToLocal() const;
};

struct BevFrame {
  double stamp = 0.0;  ///< s
  Pose2D pose;         ///< odom <- base_link when the frame was taken
  cv::Mat image;       ///< BEV image (any type cv::warpPerspective takes)
  cv::Mat valid;       ///< CV_8UC1 mask, 255 = seen
};

struct Patch {
  cv::Mat image;              ///< side_px x side_px, the frame's type; 0 where invalid
  double valid_fraction = 0;  ///< in [0, 1]
  double source_stamp = 0;    ///< s, stamp of the BEV frame it was cut from
  Pose2D source_pose;         ///< pose of the robot when that frame was taken
  double distance = 0;        ///< m, from the source pose to the query pose
};

class ViewpointBuffer {
 public:
  enum class AddResult {
    kAdded,           ///< kept
    kTooClose,        ///< moved less than min_travel since the last kept frame: not kept
    kResetTimeJump,   ///< stamp went backwards (e.g. a bag restarted): buffer cleared, then kept
  };

  /// @throws std::invalid_argument when a spec is invalid.
  ViewpointBuffer(const BevSpec& bev, const ViewpointBufferParams& params = {},
                  const PatchSpec& patch = {});

  /// Offers a BEV frame. The images are shared, not copied (cv::Mat reference counting): the
  /// caller must not write to them afterwards.
  /// @throws std::invalid_argument when the image or mask does not match the BEV spec, or the
  ///         pose / stamp is not finite.
  AddResult add(double stamp, const Pose2D& pose, const cv::Mat& bev, const cv::Mat& valid);

  /// Patches of the ground square under `query`, cut from every kept frame within max_distance,
  /// newest frame first; patches below min_valid_fraction are left out.
  /// @throws std::invalid_argument when the pose is not finite.
  std::vector<Patch> patchesAt(const Pose2D& query) const;

  /// Cuts the square under `query` out of one frame (no validity threshold applied).
  Patch cut(const BevFrame& frame, const Pose2D& query) const;

  /// Frame pixel -> patch pixel mapping used by cut(): patch (c, r, 1) -> frame BEV (c, r, 1).
  Eigen::Matrix3d patchToFrameBev(const Pose2D& frame_pose, const Pose2D& query) const;

  const std::deque<BevFrame>& frames() const { return frames_; }
  std::size_t size() const { return frames_.size(); }
  void clear() { frames_.clear(); }
  const BevSpec& bevSpec() const { return bev_; }
  const ViewpointBufferParams& params() const { return params_; }
  const PatchSpec& patchSpec() const { return patch_; }

 private:
  BevSpec bev_;
  ViewpointBufferParams params_;
  PatchSpec patch_;
  std::deque<BevFrame> frames_;  // oldest first
};

}  // namespace core
}  // namespace sterling
