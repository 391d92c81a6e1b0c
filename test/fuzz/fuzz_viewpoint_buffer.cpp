// ViewpointBuffer: arbitrary BEV / buffer / patch specs, then a sequence of frames (any stamps,
// poses, image types and sizes) and patch queries at arbitrary poses. Contract: specs and bad
// frames throw std::invalid_argument; the buffer keeps at most max_frames frames in stamp order,
// all within max_distance of the newest; patches are side_px square, of the frame's type, with a
// valid fraction in [min_valid_fraction, 1] and a source within max_distance.
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>

#include "fuzz_common.hpp"
#include "sterling/core/viewpoint_buffer.hpp"

using namespace sterling;

namespace {

core::Pose2D pose(fuzz::Input& in, const core::Pose2D& near) {
  core::Pose2D p;
  if (in.u8() < 0xe0) {  // a step from the last pose
    p.x = near.x + in.real(-0.5, 0.5);
    p.y = near.y + in.real(-0.5, 0.5);
    p.theta = near.theta + in.real(-1.0, 1.0);
  } else {
    p.x = in.real(-100.0, 100.0);
    p.y = in.real(-100.0, 100.0);
    p.theta = in.real(-10.0, 10.0);
  }
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  core::BevSpec bev;
  bev.resolution = in.real(2.0, 40.0);
  bev.x_min = in.real(-1.0, 2.0);
  bev.x_max = in.real(0.0, 5.0);
  bev.half_width = in.real(0.1, 2.5);
  core::ViewpointBufferParams params;
  params.min_travel = in.real(0.0, 0.5);
  params.max_frames = in.integer(0, 12);
  params.max_distance = in.real(0.0, 5.0);
  core::PatchSpec patch;
  patch.side_px = in.integer(0, 48);
  patch.side_m = in.real(0.0, 1.0);
  patch.min_valid_fraction = in.real(0.0, 1.0);
  std::optional<core::ViewpointBuffer> buf;
  try {
    buf.emplace(bev, params, patch);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  // Each frame and each patch is an image: keep runs fast.
  if (static_cast<long>(bev.width()) * bev.height() > 160L * 160L || patch.side_px > 128) return 0;

  static const int kTypes[] = {CV_8UC3, CV_8UC1, CV_16UC3, CV_32FC1, CV_8UC4, CV_64FC2};
  double stamp = in.real(0.0, 100.0);
  core::Pose2D last;
  while (!in.empty()) {
    const std::uint8_t op = in.u8();
    if (op % 3 != 2) {  // a frame
      stamp = (op & 0x80) ? in.real(stamp - 10.0, stamp + 10.0) : stamp + in.real(0.0, 0.2);
      const core::Pose2D p = pose(in, last);
      int rows = bev.height(), cols = bev.width(), type = kTypes[(op >> 3) % 6], mask_type = CV_8UC1;
      if ((op & 0x44) == 0x44) {  // mismatched sizes or mask type
        rows = in.integer(0, 170);
        cols = in.integer(0, 170);
        if (in.flag()) mask_type = CV_8UC3;
      }
      if (rows < 0 || cols < 0 || static_cast<long>(rows) * cols > 170L * 170L) continue;
      cv::Mat image(rows, cols, type, cv::Scalar::all(in.u8()));
      cv::Mat valid(rows, cols, mask_type, cv::Scalar::all(0));
      const std::uint8_t a = in.u8(), b = in.u8();
      // A band pattern of seen pixels: ((r * 7 + c * 3 + a) % 16) < (b % 17) at row r and byte c,
      // which repeats every 16 rows and bytes, so one 16 x 16 tile is built and OpenCV repeats it.
      // (Filled pixel by pixel under the sanitizers' comparison tracing, one 777-byte input of
      // about a hundred frames took 15 s, and over libFuzzer's 30 s timeout on a loaded machine.)
      if (!valid.empty()) {
        cv::Mat tile(16, 16, CV_8UC1);
        for (int r = 0; r < 16; ++r)
          for (int c = 0; c < 16; ++c) tile.at<std::uint8_t>(r, c) = ((r * 7 + c * 3 + a) % 16) < (b % 17) ? 255 : 0;
        const int bytes = valid.cols * valid.channels();
        cv::Mat band;
        cv::repeat(tile, (valid.rows + 15) / 16, (bytes + 15) / 16, band);
        band(cv::Rect(0, 0, bytes, valid.rows)).copyTo(valid.reshape(1, valid.rows));
      }
      // A frame of another type than the buffered ones (unless a time jump restarts the buffer).
      const bool other_type = !buf->frames().empty() && !(stamp < buf->frames().back().stamp) &&
                              image.type() != buf->frames().front().image.type();
      try {
        const auto r = buf->add(stamp, p, image, valid);
        FUZZ_CHECK(rows == bev.height() && cols == bev.width() && mask_type == CV_8UC1 && p.isFinite() &&
                       std::isfinite(stamp) && !other_type,
                   "add accepted a bad frame");
        if (r != core::ViewpointBuffer::AddResult::kTooClose) last = p;
      } catch (const std::invalid_argument&) {
        FUZZ_CHECK(rows != bev.height() || cols != bev.width() || mask_type != CV_8UC1 || !p.isFinite() ||
                       !std::isfinite(stamp) || image.empty() || other_type,
                   "add refused a good frame");
      }
      FUZZ_CHECK(buf->size() <= static_cast<std::size_t>(params.max_frames), "%zu frames kept, max %d", buf->size(),
                 params.max_frames);
      const auto& frames = buf->frames();
      for (std::size_t i = 0; i + 1 < frames.size(); ++i)
        FUZZ_CHECK(frames[i].stamp <= frames[i + 1].stamp, "frames out of stamp order");
      if (!frames.empty())
        for (const auto& f : frames)
          FUZZ_CHECK(!(f.pose.distanceTo(frames.back().pose) > params.max_distance), "a frame %g m away was kept",
                     f.pose.distanceTo(frames.back().pose));
    } else {  // patches under a pose
      const core::Pose2D q = pose(in, last);
      try {
        const auto patches = buf->patchesAt(q);
        FUZZ_CHECK(q.isFinite(), "patchesAt accepted a non-finite pose");
        FUZZ_CHECK(patches.size() <= buf->size(), "%zu patches from %zu frames", patches.size(), buf->size());
        for (const auto& pt : patches) {
          FUZZ_CHECK(pt.image.rows == patch.side_px && pt.image.cols == patch.side_px, "patch %d x %d",
                     pt.image.cols, pt.image.rows);
          FUZZ_CHECK(pt.valid_fraction >= patch.min_valid_fraction && pt.valid_fraction <= 1.0,
                     "valid fraction %g", pt.valid_fraction);
          FUZZ_CHECK(!(pt.distance > params.max_distance), "patch from %g m", pt.distance);
        }
        if (!buf->frames().empty()) {
          const core::Patch c = buf->cut(buf->frames().front(), q);
          FUZZ_CHECK(c.image.type() == buf->frames().front().image.type(), "cut changed the type");
          FUZZ_CHECK(c.valid_fraction >= 0.0 && c.valid_fraction <= 1.0, "cut valid fraction %g", c.valid_fraction);
        }
      } catch (const std::invalid_argument&) {
        FUZZ_CHECK(!q.isFinite(), "patchesAt refused a finite pose");
      }
    }
  }
  return 0;
}
