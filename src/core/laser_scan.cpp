#include "sterling/core/laser_scan.hpp"

#include <cmath>

namespace sterling {
namespace core {

ScanPoints scanToPoints(const ScanGeometry& g, const float* ranges, std::size_t n,
                        const Eigen::Isometry3d& base_from_scanner) {
  ScanPoints out;
  out.points.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    float r = ranges[k];
    if (std::isinf(r) && r > 0.0f) {
      ++out.free_rays;
      continue;
    }
    if (std::isinf(r)) {
      // REP 117: too close to measure. Dropping it would read a blinded scanner as an empty world.
      r = g.range_min;
      ++out.too_close;
    } else if (std::isnan(r) || r < g.range_min || r > g.range_max) {
      ++out.invalid;
      continue;
    }
    const double a = g.angle_min + k * g.angle_increment;  // in float, as the message defines the beams
    const Eigen::Vector3d p = base_from_scanner * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0);
    if (p.allFinite())
      out.points.emplace_back(p.x(), p.y());
    else
      ++out.invalid;
  }
  return out;
}

}  // namespace core
}  // namespace sterling
