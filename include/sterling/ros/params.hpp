// Parameter loading for the nodelets: defaults come from the core structs, values are checked
// against their ranges, and a wrong value fails loudly naming the parameter and the allowed range.
#pragma once

#include <ros/node_handle.h>

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "sterling/core/camera_model.hpp"
#include "sterling/core/navigator.hpp"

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

/// A tf frame name: ~name if set, else ~robot/name (the robot YAML's `robot:` section, which the
/// simulator also reads, so one key names the robot's frames for both), else `def`. Empty counts as
/// unset. (The costmap's own frame, `costmap/frame`, is a separate choice: base_link or odom.)
inline std::string frameParam(const ros::NodeHandle& pnh, const std::string& name, const std::string& def) {
  std::string v;
  if (pnh.getParam(name, v) && !v.empty()) return v;
  if (pnh.getParam("robot/" + name, v) && !v.empty()) return v;
  return def;
}

/// ~name (private handle) or `def`; throws std::invalid_argument when it is set but not a boolean
/// (a "false" string would otherwise read as the default).
inline bool paramBool(const ros::NodeHandle& pnh, const std::string& name, bool def) {
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(name, v)) return def;
  if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean)
    throw std::invalid_argument("parameter " + pnh.resolveName(name) + " must be true or false");
  return static_cast<bool>(v);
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

/// Every field of core::NavigatorParams (planner fields included) from ~<ns>/<field>, defaults from
/// the core struct, one list for all (core::visitNavigatorFields). A value of the wrong type, an
/// unknown key under ~<ns> and an out-of-range value throw std::invalid_argument naming the
/// parameter: a misspelt or mistyped key is never silently ignored.
inline core::NavigatorParams loadNavigatorParams(const ros::NodeHandle& pnh, const std::string& ns = "planner") {
  core::NavigatorParams p;
  std::set<std::string> known;
  auto read = [&](const char* field, auto& value) {
    using T = std::decay_t<decltype(value)>;
    const std::string key = ns + "/" + field;
    known.insert(field);
    XmlRpc::XmlRpcValue v;
    if (!pnh.getParam(key, v)) return;
    const auto type = v.getType();
    const std::string name = pnh.resolveName(key);
    if constexpr (std::is_same_v<T, bool>) {
      if (type != XmlRpc::XmlRpcValue::TypeBoolean) throw std::invalid_argument("parameter " + name + " must be true or false");
      value = static_cast<bool>(v);
    } else if constexpr (std::is_same_v<T, int>) {
      if (type != XmlRpc::XmlRpcValue::TypeInt) throw std::invalid_argument("parameter " + name + " must be an integer");
      value = static_cast<int>(v);
    } else {
      if (type == XmlRpc::XmlRpcValue::TypeInt)
        value = static_cast<int>(v);
      else if (type == XmlRpc::XmlRpcValue::TypeDouble)
        value = static_cast<double>(v);
      else
        throw std::invalid_argument("parameter " + name + " must be a number");
    }
  };
  core::visitNavigatorFields(p, read);
  XmlRpc::XmlRpcValue all;
  if (pnh.getParam(ns, all) && all.getType() == XmlRpc::XmlRpcValue::TypeStruct)
    for (const auto& kv : all)
      if (!known.count(kv.first))
        throw std::invalid_argument("unknown parameter " + pnh.resolveName(ns + "/" + kv.first) +
                                    " (see the README's planner parameters)");
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(e.what()) + " (parameters under " + pnh.resolveName(ns) + ")");
  }
  return p;
}

}  // namespace ros_glue
}  // namespace sterling
