// Parameter loading for the nodelets: defaults come from the core structs, values are checked
// against their ranges, and a wrong value fails loudly naming the parameter and the allowed range.
#pragma once

#include <ros/node_handle.h>

#include <sstream>
#include <stdexcept>
#include <string>

#include "sterling/core/camera_model.hpp"

namespace sterling {
namespace ros_glue {

/// ~name (private handle) or `def`; throws std::invalid_argument outside [lo, hi].
inline double paramInRange(const ros::NodeHandle& pnh, const std::string& name, double def, double lo, double hi) {
  double v = def;
  pnh.param(name, v, def);
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << "parameter " << pnh.resolveName(name) << " = " << v << " is outside [" << lo << ", " << hi << "]";
    throw std::invalid_argument(os.str());
  }
  return v;
}

inline int paramInRange(const ros::NodeHandle& pnh, const std::string& name, int def, int lo, int hi) {
  int v = def;
  pnh.param(name, v, def);
  if (v < lo || v > hi) {
    std::ostringstream os;
    os << "parameter " << pnh.resolveName(name) << " = " << v << " is outside [" << lo << ", " << hi << "]";
    throw std::invalid_argument(os.str());
  }
  return v;
}

/// The BEV's ground region from ~bev/{resolution, x_min, x_max, half_width} (core defaults).
inline core::BevSpec loadBevSpec(const ros::NodeHandle& pnh) {
  const core::BevSpec d;
  core::BevSpec s;
  s.resolution = paramInRange(pnh, "bev/resolution", d.resolution, 1.0, 1000.0);
  s.x_min = paramInRange(pnh, "bev/x_min", d.x_min, -50.0, 50.0);
  s.x_max = paramInRange(pnh, "bev/x_max", d.x_max, -50.0, 100.0);
  s.half_width = paramInRange(pnh, "bev/half_width", d.half_width, 0.05, 50.0);
  s.validate();
  return s;
}

}  // namespace ros_glue
}  // namespace sterling
