// Private helper of the core: Eigen <-> OpenCV matrix conversion.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace sterling {
namespace core {
namespace detail {

inline cv::Mat toCv(const Eigen::Matrix3d& m) {
  cv::Mat out(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

}  // namespace detail
}  // namespace core
}  // namespace sterling
